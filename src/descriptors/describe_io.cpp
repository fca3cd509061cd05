// SPDX-License-Identifier: GPL-3.0-or-later
// The descriptor text file; the format is documented in describe_io.hpp.
#include "coseg/describe_io.hpp"

#include <charconv>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>
#include <vector>

#include "coseg/errors.hpp"
#include "coseg/mesh.hpp"

namespace coseg {

namespace {

constexpr std::string_view kMagic = "# coseg descriptors v1";
constexpr std::string_view kOptionsPrefix = "# options: ";
constexpr std::string_view kRowsPrefix = "# rows: ";

const char* kindName(DescriptorKind kind) {
  switch (kind) {
    case DescriptorKind::Agd: return "agd";
    case DescriptorKind::ConformalFactor: return "cf";
    case DescriptorKind::Sdf: return "sdf";
    case DescriptorKind::ShapeContext: return "sc";
    case DescriptorKind::Hks: return "hks";
    case DescriptorKind::Extra: return "extra";
  }
  return "extra";
}

bool parseKind(std::string_view text, DescriptorKind* kind) {
  for (int k = 0; k < kDescriptorKinds; ++k) {
    const auto candidate = static_cast<DescriptorKind>(k);
    if (text == kindName(candidate)) {
      *kind = candidate;
      return true;
    }
  }
  return false;
}

bool validName(const std::string& name) {
  if (name.empty()) return false;
  for (char c : name)
    if (c == ',' || c == ':' || c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f') return false;
  return true;
}

std::string escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    if (c == '\\') out += "\\\\";
    else if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else out += c;
  }
  return out;
}

std::vector<std::string_view> split(std::string_view line, char separator) {
  std::vector<std::string_view> fields;
  size_t start = 0;
  while (true) {
    const size_t end = line.find(separator, start);
    if (end == std::string_view::npos) {
      fields.push_back(line.substr(start));
      return fields;
    }
    fields.push_back(line.substr(start, end - start));
    start = end + 1;
  }
}

// Reads the file line by line and names the line in every error.
class LineReader {
 public:
  LineReader(const std::string& path, std::string contents) : path_(path), contents_(std::move(contents)) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw IoError("descriptor file '" + path_ + "' line " + std::to_string(lineNumber_) + ": " + what);
  }

  bool atEnd() const { return position_ >= contents_.size(); }

  // The next line without its '\n' (and a '\r' before it). A last line with
  // no '\n' means the file was cut short.
  std::string_view next(const char* expected) {
    ++lineNumber_;
    if (atEnd()) fail(std::string("file ends where ") + expected + " was expected (truncated?)");
    const size_t end = contents_.find('\n', position_);
    if (end == std::string::npos) fail("last line has no line break (truncated?)");
    std::string_view line(contents_.data() + position_, end - position_);
    position_ = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  }

  int lineNumber() const { return lineNumber_; }

 private:
  std::string path_;
  std::string contents_;
  size_t position_ = 0;
  int lineNumber_ = 0;
};

bool parseCount(std::string_view text, long long* value) {
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, *value);
  return ec == std::errc() && ptr == end && *value >= 0;
}

}  // namespace

void writeDescriptors(const std::string& path, const FaceDescriptors& descriptors, const std::string& optionsText) {
  const Eigen::Index rows = descriptors.values.rows();
  const Eigen::Index cols = descriptors.values.cols();
  if (static_cast<Eigen::Index>(descriptors.names.size()) != cols ||
      static_cast<Eigen::Index>(descriptors.kinds.size()) != cols)
    throw InvalidInput("descriptors for '" + path + "': " + std::to_string(cols) + " columns but " +
                       std::to_string(descriptors.names.size()) + " names and " +
                       std::to_string(descriptors.kinds.size()) + " kinds");
  for (Eigen::Index c = 0; c < cols; ++c)
    if (!validName(descriptors.names[c]))
      throw InvalidInput("descriptors for '" + path + "': column " + std::to_string(c) + " name '" +
                         descriptors.names[c] + "' is empty or contains ',', ':' or whitespace");

  std::string out;
  out.reserve(static_cast<size_t>(rows * cols * 24 + 256));
  out += kMagic;
  out += '\n';
  out += kOptionsPrefix;
  out += escape(optionsText);
  out += '\n';
  out += std::string(kRowsPrefix) + std::to_string(rows) + " columns: " + std::to_string(cols) + "\n";
  for (Eigen::Index c = 0; c < cols; ++c) {
    if (c > 0) out += ',';
    out += descriptors.names[c];
    out += ':';
    out += kindName(descriptors.kinds[c]);
  }
  out += '\n';
  char buffer[64];
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) {
      if (c > 0) out += ',';
      // max_digits10 significant digits: the shortest width that makes every
      // double survive the text round trip unchanged.
      const auto result = std::to_chars(buffer, buffer + sizeof buffer, descriptors.values(r, c),
                                        std::chars_format::general, std::numeric_limits<double>::max_digits10);
      out.append(buffer, result.ptr);
    }
    out += '\n';
  }
  writeFileAtomically(path, out);
}

FaceDescriptors readDescriptors(const std::string& path, std::string* optionsText) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("descriptor file '" + path + "' cannot be opened for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw IoError("descriptor file '" + path + "' could not be read");
  LineReader reader(path, buffer.str());

  if (reader.next("the first line '# coseg descriptors v1'") != kMagic)
    reader.fail("expected '# coseg descriptors v1' (not a coseg descriptor file, or another version)");

  const std::string_view optionsLine = reader.next("the options line");
  if (optionsLine.substr(0, kOptionsPrefix.size()) != kOptionsPrefix &&
      optionsLine != kOptionsPrefix.substr(0, kOptionsPrefix.size() - 1))
    reader.fail("expected the options line '# options: ...'");
  if (optionsText) {
    const std::string_view escaped =
        optionsLine.size() >= kOptionsPrefix.size() ? optionsLine.substr(kOptionsPrefix.size()) : std::string_view();
    std::string text;
    for (size_t i = 0; i < escaped.size(); ++i) {
      if (escaped[i] != '\\') {
        text += escaped[i];
        continue;
      }
      if (++i == escaped.size()) reader.fail("options line ends in a lone backslash");
      if (escaped[i] == '\\') text += '\\';
      else if (escaped[i] == 'n') text += '\n';
      else if (escaped[i] == 'r') text += '\r';
      else reader.fail(std::string("options line has an unknown escape '\\") + escaped[i] + "'");
    }
    *optionsText = std::move(text);
  }

  const std::string_view shapeLine = reader.next("the line '# rows: <n> columns: <d>'");
  long long rows = 0, cols = 0;
  {
    const std::string_view columnsWord = " columns: ";
    const size_t at = shapeLine.find(columnsWord);
    if (shapeLine.substr(0, kRowsPrefix.size()) != kRowsPrefix || at == std::string_view::npos ||
        !parseCount(shapeLine.substr(kRowsPrefix.size(), at - kRowsPrefix.size()), &rows) ||
        !parseCount(shapeLine.substr(at + columnsWord.size()), &cols) || rows > std::numeric_limits<int>::max() ||
        cols > 1000000)
      reader.fail("expected '# rows: <n> columns: <d>' with non-negative counts");
  }

  FaceDescriptors result;
  const std::string_view headerLine = reader.next("the column header row");
  if (cols > 0) {
    const auto fields = split(headerLine, ',');
    if (static_cast<long long>(fields.size()) != cols)
      reader.fail("header names " + std::to_string(fields.size()) + " columns, expected " + std::to_string(cols));
    for (const std::string_view field : fields) {
      const size_t colon = field.find(':');
      DescriptorKind kind{};
      if (colon == std::string_view::npos || colon == 0 || !parseKind(field.substr(colon + 1), &kind))
        reader.fail("header column '" + std::string(field) +
                    "' is not name:kind with kind one of agd, cf, sdf, sc, extra");
      std::string name(field.substr(0, colon));
      if (!validName(name)) reader.fail("header column name '" + name + "' contains whitespace");
      result.names.push_back(std::move(name));
      result.kinds.push_back(kind);
    }
  } else if (!headerLine.empty()) {
    reader.fail("header row should be empty for 0 columns");
  }

  result.values.resize(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  for (long long r = 0; r < rows; ++r) {
    const std::string line = std::string(reader.next("a data row"));
    if (cols == 0) {
      if (!line.empty()) reader.fail("data row should be empty for 0 columns");
      continue;
    }
    const char* p = line.data();
    const char* end = p + line.size();
    for (long long c = 0; c < cols; ++c) {
      double value = 0;
      const auto [ptr, ec] = std::from_chars(p, end, value);
      if (ec != std::errc() || ptr == p)
        reader.fail("value " + std::to_string(c + 1) + " of row " + std::to_string(r + 1) +
                    " is not a number (expected " + std::to_string(cols) + " values)");
      result.values(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = value;
      p = ptr;
      if (c + 1 < cols) {
        if (p == end || *p != ',')
          reader.fail("row " + std::to_string(r + 1) + " has " + std::to_string(c + 1) + " values, expected " +
                      std::to_string(cols));
        ++p;
      }
    }
    if (p != end)
      reader.fail("row " + std::to_string(r + 1) + " has more than " + std::to_string(cols) +
                  " values or trailing characters");
  }
  if (!reader.atEnd()) {
    reader.next("nothing");
    reader.fail("more rows than the " + std::to_string(rows) + " announced");
  }
  return result;
}

}  // namespace coseg
