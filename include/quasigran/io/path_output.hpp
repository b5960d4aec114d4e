#pragma once
// Output of a static path (statics/incremental.hpp): one CSV row per record (records[0], the
// initial state, first), and the JSON summary the CLI writes beside it.
#include "quasigran/statics/incremental.hpp"
#include "quasigran/study/table.hpp"

#include <nlohmann/json.hpp>
#include <string>

namespace qg {

// The CSV columns (records[0] first): what write_path_csv writes and Python's records hold.
study::Table path_table(const statics::PathResult& r);
void write_path_csv(const statics::PathResult& r, const std::string& path);
nlohmann::json to_json(const statics::PathResult& r, const statics::PathSettings& s);

}  // namespace qg
