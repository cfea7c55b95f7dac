// The CSV text of a long table of numbers (the twin of plain_csv in
// stewart_pin/outputs/export.py, its oracle): the bytes pandas' to_csv(index=False) writes.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace stewart {

// One column of a table: float64 values (a missing value is NaN) or texts (a missing one empty).
struct CsvColumn {
  const double* values = nullptr;               // rows values, or null for a text column
  const std::vector<std::string>* texts = nullptr;
};

// Append a float as Python's repr writes it (the shortest text that reads back to the same
// double: exponent form when the decimal point falls before the 4th digit after it or after
// the 16th before it, else fixed with at least one digit after the point); NaN appends nothing.
void append_float_repr(std::string& out, double value);

// Write the header and the rows to `path`, `eol` after each line; an open or write failure
// throws std::runtime_error "PATH: the system's reason".
void write_csv(const std::string& path, const std::vector<std::string>& names,
               const std::vector<CsvColumn>& columns, std::size_t rows, const std::string& eol);

}  // namespace stewart
