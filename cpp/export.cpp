#include "export.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>

namespace stewart {

void append_float_repr(std::string& out, double value) {
  if (std::isnan(value)) return;
  if (std::isinf(value)) {
    out += value > 0 ? "inf" : "-inf";
    return;
  }
  // the shortest round-trip digits, in exponent form: [-]d[.ddd]e(+|-)XX
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, value, std::chars_format::scientific);
  const char* p = buf;
  if (*p == '-') {
    out += '-';
    ++p;
  }
  char digits[24];
  int n = 0;
  for (; p < r.ptr && *p != 'e'; ++p)
    if (*p != '.') digits[n++] = *p;
  // the exponent: 'e', its sign, its digits, up to r.ptr (to_chars writes no terminator)
  int exponent = 0;
  for (const char* q = p + 2; q < r.ptr; ++q) exponent = 10 * exponent + (*q - '0');
  if (p[1] == '-') exponent = -exponent;
  const int point = exponent + 1;  // value = 0.d1d2... x 10^point (Python's decpt)
  if (point <= -4 || point > 16) {
    out += digits[0];
    if (n > 1) {
      out += '.';
      out.append(digits + 1, n - 1);
    }
    out += exponent < 0 ? "e-" : "e+";
    const int e = std::abs(exponent);
    if (e < 10) out += '0';
    out += std::to_string(e);
  } else if (point <= 0) {
    out += "0.";
    out.append(-point, '0');
    out.append(digits, n);
  } else if (point >= n) {
    out.append(digits, n);
    out.append(point - n, '0');
    out += ".0";
  } else {
    out.append(digits, point);
    out += '.';
    out.append(digits + point, n - point);
  }
}

void write_csv(const std::string& path, const std::vector<std::string>& names,
               const std::vector<CsvColumn>& columns, std::size_t rows, const std::string& eol) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "wb"), std::fclose);
  if (!f) throw std::runtime_error(path + ": " + std::strerror(errno));
  std::string text;
  auto flush = [&] {
    if (std::fwrite(text.data(), 1, text.size(), f.get()) != text.size())
      throw std::runtime_error(path + ": " + std::strerror(errno));
    text.clear();
  };
  for (std::size_t j = 0; j < names.size(); ++j) {
    if (j) text += ',';
    text += names[j];
  }
  text += eol;
  for (std::size_t i = 0; i < rows; ++i) {
    for (std::size_t j = 0; j < columns.size(); ++j) {
      if (j) text += ',';
      if (columns[j].values != nullptr)
        append_float_repr(text, columns[j].values[i]);
      else
        text += (*columns[j].texts)[i];
    }
    text += eol;
    if (text.size() > (1u << 20)) flush();
  }
  flush();
  if (std::fflush(f.get()) != 0) throw std::runtime_error(path + ": " + std::strerror(errno));
}

}  // namespace stewart
