// Tables of a job's records and their CSV (quasigran/study/table.hpp).
#include "quasigran/study/table.hpp"

#include "quasigran/io/state_io.hpp"

#include <cstdio>
#include <ostream>

namespace qg::study {

Column& Table::add(std::string name, const char* format) {
  columns.push_back(Column{std::move(name), format, {}});
  return columns.back();
}

void write_csv(const Table& table, const std::string& path) {
  for (const Column& c : table.columns)
    if (c.values.size() != table.rows())
      throw Error("write_csv: column " + c.name + " has " + std::to_string(c.values.size()) + " rows, not " +
                  std::to_string(table.rows()));
  write_file_atomic(path, [&](std::ostream& o) {
    io_detail::ChunkedText text(o);
    for (std::size_t k = 0; k < table.columns.size(); ++k)
      text.text() += (k ? "," : "") + table.columns[k].name;
    text.text() += '\n';
    char buf[64];
    for (std::size_t row = 0; row < table.rows(); ++row) {
      for (std::size_t k = 0; k < table.columns.size(); ++k) {
        if (k) text.text() += ',';
        std::snprintf(buf, sizeof buf, table.columns[k].format, table.columns[k].values[row]);
        text.text() += buf;
      }
      text.text() += '\n';
      text.flush(false);
    }
    text.flush(true);
  });
}

}  // namespace qg::study
