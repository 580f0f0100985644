"""The JSON Schema (docs/script.schema.json) agrees with the reader: every example validates, and
scripts the reader refuses for their shape (unknown key, wrong type, bad range, unknown track) are
refused by the schema too.
    python3 tests/script/test-schema.py SOURCE_DIR MDMP"""
import copy, glob, json, os, subprocess, sys, tempfile

try:
    import jsonschema
except ImportError:
    print("SKIP: python3-jsonschema is missing (bash scripts/install-deps.sh)")
    sys.exit(77)

src, mdmp = sys.argv[1], sys.argv[2]
schema = json.load(open(os.path.join(src, "docs", "script.schema.json")))
jsonschema.Draft202012Validator.check_schema(schema)
validator = jsonschema.Draft202012Validator(schema)
examples = sorted(glob.glob(os.path.join(src, "docs", "examples", "*.json")))
assert examples, "no examples"
for path in examples:
    errors = list(validator.iter_errors(json.load(open(path))))
    assert not errors, f"{path}: {errors[0].message} at {list(errors[0].path)}"
    print(f"{os.path.basename(path)}: valid")

base = json.load(open(os.path.join(src, "docs", "examples", "paper-comparison.json")))
bad = [
    ("unknown key", lambda j: j["panels"][0].update({"zoness": True})),
    ("wrong type", lambda j: j.update({"fps": "fast"})),
    ("bad range", lambda j: j["panels"][1]["zones"].update({"scale": -1})),
    ("unknown track", lambda j: j["panels"][0].update({"tracks": ["bones"]})),
    ("two kinds", lambda j: j["outputs"][0].update({"png": "frames"})),
    ("bad size", lambda j: j.update({"size": [8, 1080]})),
]
with tempfile.TemporaryDirectory() as t:
    for what, change in bad:
        j = copy.deepcopy(base)
        change(j)
        assert list(validator.iter_errors(j)), f"the schema accepts a script with a {what}"
        p = os.path.join(t, "s.json")
        json.dump(j, open(p, "w"))
        r = subprocess.run([mdmp, "render", p, "--check", "--out-dir", t], capture_output=True, text=True)
        assert r.returncode == 1, f"{what}: mdmp exited {r.returncode}: {r.stderr}"
        assert "s.json: /" in r.stderr, f"{what}: {r.stderr}"
        print(f"{what}: refused by both ({r.stderr.strip().splitlines()[0]})")
