#pragma once
// A job's CSV as columns of numbers: one source for the CSV file the CLI writes and for Python's
// `.records` (a dict of numpy arrays named like the CSV columns). Integer columns hold exact
// integers as doubles and print without a decimal point.
#include <string>
#include <vector>

namespace qg::study {

struct Column {
  std::string name;
  const char* format = "%.17g";  // printf format of one value in the CSV ("%.10g", "%.0f" for integers)
  std::vector<double> values;
};

struct Table {
  std::vector<Column> columns;  // all of the same length, in CSV order
  Column& add(std::string name, const char* format);
  std::size_t rows() const { return columns.empty() ? 0 : columns.front().values.size(); }
};

// The CSV text: a header line of the column names, then one line per row; written atomically
// (write_file_atomic).
void write_csv(const Table& table, const std::string& path);

}  // namespace qg::study
