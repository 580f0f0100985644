#!/usr/bin/python3
"""Writes the seed corpora of tests/fuzz/corpus/ (small valid files of every format the fuzzers read).
The seeds are committed; this script documents where they come from and remakes them:
    /usr/bin/python3 tests/fuzz/make-seeds.py   (from the repository root; numpy, assimp-testmodels)
"""
import glob, io, json, os, shutil, struct

import numpy as np

C = 'tests/fuzz/corpus/'
rng = np.random.default_rng(1)


def write_safetensors(path, tensors, meta):
    hdr = {'__metadata__': meta}
    off, data = 0, b''
    for k in sorted(tensors):
        t = tensors[k].tobytes()
        hdr[k] = {'dtype': 'F32', 'shape': list(tensors[k].shape), 'data_offsets': [off, off + len(t)]}
        off += len(t)
        data += t
    js = json.dumps(hdr).encode()
    js += b' ' * ((8 - len(js) % 8) % 8)
    open(path, 'wb').write(struct.pack('<Q', len(js)) + js + data)


def npy(a):
    f = io.BytesIO()
    np.save(f, a)
    return f.getvalue()


for d in ['npy', 'npz', 'safetensors', 'model-config', 'bvh', 'joint-map', 'results', 'text-encoder', 'script']:
    os.makedirs(C + d, exist_ok=True)

# A model of the smallest sizes, from the tiny_linear fixture's tensor names (every weight reached).
b = open('tests/fixtures/tiny_linear.model.safetensors', 'rb').read()
n = struct.unpack('<Q', b[:8])[0]
h = json.loads(b[8:8 + n])
meta = h.pop('__metadata__')
cfg = json.loads(meta['mdmp.config'])
cfg.update(n_feats=3, n_frames=4, latent_dim=4, num_layers=1, num_heads=2, ff_size=8, prefix_frames=2, diffusion_steps=4,
           name='fuzz-seed', source='tests/fuzz/make-seeds.py')
dims = {32: 4, 12: 3, 64: 8, 96: 12}
tensors = {}
for k, v in h.items():
    if k.startswith('seqTransEncoder.layers.') and not k.startswith('seqTransEncoder.layers.0.'):
        continue
    shape = [6, 1, 4] if len(v['shape']) == 3 else [dims.get(d, d) for d in v['shape']]
    tensors[k] = np.ones(shape, np.float32) if 'std' in k else rng.standard_normal(shape).astype(np.float32)
write_safetensors(C + 'safetensors/tiny-model.safetensors', tensors, dict(meta, **{'mdmp.config': json.dumps(cfg)}))
write_safetensors(C + 'safetensors/two-tensors.safetensors',
                  {'a': np.arange(6, dtype=np.float32).reshape(2, 3), 'b': np.zeros((0,), np.float32)}, {'k': 'v'})
open(C + 'model-config/tiny.json', 'w').write(json.dumps(cfg))
c2 = dict(cfg, representation='hml_vec', n_feats=263, use_gcn=True, cond_mode='text', text_embed_dim=100,
          text_encoder='glove-mean-100d', text_always_masked=False, activation='gelu', noise_schedule='cosine')
open(C + 'model-config/hml-text.json', 'w').write(json.dumps(c2))

open(C + 'npy/f4-3x4.npy', 'wb').write(npy(np.arange(12, dtype=np.float32).reshape(3, 4)))
open(C + 'npy/f8-2x22x3.npy', 'wb').write(npy(np.linspace(0, 1, 132).reshape(2, 22, 3)))
open(C + 'npy/i8-scalar.npy', 'wb').write(npy(np.array(7, dtype=np.int64)))
open(C + 'npy/u5.npy', 'wb').write(npy(np.array('hello')))
f = io.BytesIO()
np.lib.format.write_array(f, np.arange(4, dtype=np.uint16), version=(2, 0))
open(C + 'npy/v2-u2.npy', 'wb').write(f.getvalue())

np.savez(C + 'npz/stored.npz', a=np.arange(6, dtype=np.float32).reshape(2, 3), s=np.array('text'), i=np.array(3, dtype=np.int64))
np.savez_compressed(C + 'npz/deflated.npz', a=np.zeros((4, 5), np.float32), f=np.array(2.5, np.float32))

R, N = 1, 4
meta = json.dumps({'format': 'mdmp-results', 'format_version': 1, 'created_by': 'mdmp 0.1.0', 'model': 'm', 'reps': R, 'frames': N,
                   'prefix_frames': 2, 'fps': 20.0})
arrays = dict(meta=np.array(meta), pred_xyz=rng.standard_normal((R, N, 22, 3)).astype(np.float32), pred_frames=np.array(N, np.int64),
              prefix_frames=np.array(2, np.int64), fps=np.array(20, np.float32), text=np.array('walk'), seed=np.array(1, np.int64),
              guidance=np.array(1, np.float32), gt_xyz=np.zeros((3, 22, 3), np.float32),
              unc_mode_divergence_xyz=np.zeros((N, 22, 3), np.float32), unc_mode_divergence=np.zeros((N, 22), np.float32),
              mpjpe_horizons_s=np.array([0.1], np.float32), mpjpe_mm=np.array([5], np.float32))
np.savez(C + 'results/tiny.npz', **arrays)
np.savez_compressed(C + 'results/tiny-deflated.npz', **arrays)

for m in glob.glob('assets/maps/*.json'):
    shutil.copy(m, C + 'joint-map/')
for m in glob.glob('docs/examples/*.json'):
    shutil.copy(m, C + 'script/')

for i, t in enumerate(['a person walks forward', 'JumpTwist GRSData', 'playground - forward jumps, turn around', '', 'naïve café 🙂']):
    open(C + 'text-encoder/text-%d.txt' % i, 'w').write(t)
words = [b'walk', b'jump']
vocab = b'MDMPGLV1' + struct.pack('<II', len(words), 4) + b''.join(bytes([len(w)]) + w for w in words) + struct.pack('<2f', 1, 0.5) + bytes(range(8))
open(C + 'text-encoder/vocab.bin', 'wb').write(vocab)

lines = open('/usr/share/assimp/models/BVH/01_01.bvh').read().split('\n')
mi = [i for i, l in enumerate(lines) if l.strip() == 'MOTION'][0]
open(C + 'bvh/cmu-3-frames.bvh', 'w').write('\n'.join(lines[:mi + 1] + ['Frames: 3', lines[mi + 2]] + lines[mi + 3:mi + 6]) + '\n')
open(C + 'bvh/tiny.bvh', 'w').write(
    'HIERARCHY\nROOT hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n'
    '  JOINT knee\n  {\n    OFFSET 0 -10 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 -10 0\n    }\n  }\n}\n'
    'MOTION\nFrames: 2\nFrame Time: 0.0083333\n0 90 0 0 0 0 10 0 0\n1 90 0 5 0 0 20 0 0\n')
