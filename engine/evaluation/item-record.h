// One evaluated item as a row of per_item.csv: its index in the data set, id, text, status ("ok" or
// why it was skipped) and named numbers. Rows are what resuming and merging shards read back, so every
// metric of metrics.json is computed from rows alone.
#pragma once
#include <map>
#include <string>
#include <vector>

namespace mdmp {

struct item_record {
    size_t index = 0;
    std::string id, text, status = "ok";
    std::vector<std::pair<std::string, double>> values; // in column order; NaN: does not apply

    void set(const std::string & name, double v) { values.emplace_back(name, v); }
    double get(const std::string & name) const;           // NaN when absent
    bool ok() const { return status == "ok"; }
};

// CSV (RFC 4180 quoting) with the header "item,id,text,status,<value names>"; NaN is written empty.
// Every record of a file has the same value names (the first ok record's; skipped items leave them
// empty).
std::string encode_records_csv(const std::vector<item_record> & rows);
// Throws naming the file and the line.
std::vector<item_record> read_records_csv(const std::string & path);

} // namespace mdmp
