#include "engine/evaluation/item-record.h"
#include "engine/core/error.h"
#include "tests/test-util.h"

#include <cmath>
#include <limits>

using namespace mdmp;
using namespace mdmp::test;

TEST(ItemRecord, CsvRoundTrip) {
    item_record a, b, c;
    a.index = 3, a.id = "02_01", a.text = "walk, then \"run\"\nfast";
    a.set("frames", 196);
    a.set("text.mpjpe.0.5s", 240.125);
    a.set("zone_score.0.5s.0", std::numeric_limits<double>::infinity());
    b.index = 7, b.id = "x", b.status = "02_07.npy: cannot open";
    c.index = 9, c.id = "y";
    c.set("frames", 60);
    c.set("text.mpjpe.0.5s", std::numeric_limits<double>::quiet_NaN());
    c.set("zone_score.0.5s.0", 1.5);
    temp_dir d;
    write_bytes(d.file("p.csv"), encode_records_csv({a, b, c}));
    const auto r = read_records_csv(d.file("p.csv"));
    ASSERT_EQ(r.size(), 3u);
    EXPECT_EQ(r[0].index, 3u);
    EXPECT_EQ(r[0].text, a.text);
    EXPECT_EQ(r[0].get("frames"), 196);
    EXPECT_EQ(r[0].get("text.mpjpe.0.5s"), 240.125);
    EXPECT_TRUE(std::isinf(r[0].get("zone_score.0.5s.0")));
    EXPECT_FALSE(r[1].ok());
    EXPECT_EQ(r[1].status, "02_07.npy: cannot open");
    EXPECT_TRUE(r[1].values.empty());
    EXPECT_TRUE(std::isnan(r[2].get("text.mpjpe.0.5s")));
    EXPECT_TRUE(std::isnan(r[2].get("no such column")));
    write_bytes(d.file("bad.csv"), "item,id,text,status,a\n1,x,,ok,2\n2,y,,ok,zz\n");
    expect_error([&] { read_records_csv(d.file("bad.csv")); }, {"bad.csv:3", "a", "zz"});
    write_bytes(d.file("head.csv"), "id,item\n");
    expect_error([&] { read_records_csv(d.file("head.csv")); }, {"head.csv:1", "header"});
}
