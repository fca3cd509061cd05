// SPDX-License-Identifier: GPL-3.0-or-later
// Loading and saving meshes: OFF, OBJ, PLY (ASCII, binary little/big endian)
// and STL (ASCII, binary); glTF through gltf_io.cpp. Every failure is an
// IoError "PATH: what is wrong".
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "coseg/errors.hpp"
#include "coseg/mesh.hpp"
#include "mesh/gltf_io.hpp"

namespace coseg {
namespace {

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

void requireReadableFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw IoError(path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw IoError(path + ": is a folder, not a mesh file");
  if (!std::ifstream(path, std::ios::binary)) throw IoError(path + ": cannot open for reading (permissions?)");
}

std::string readWholeFile(const std::string& path) {
  requireReadableFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open for reading (permissions?)");
  // A regular file in one allocation of its size: a file larger than the
  // memory the process may have throws std::bad_alloc here ("not enough
  // memory"), where a stream copy would stop quietly and leave a truncated
  // file to parse. What is left (all of a pipe's data) by a stream copy.
  std::string data;
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::is_regular_file(path, ec) ? std::filesystem::file_size(path, ec) : 0;
  if (!ec && size > 0) {
    data.resize(static_cast<size_t>(size));
    in.read(data.data(), static_cast<std::streamsize>(size));
    data.resize(static_cast<size_t>(in.gcount()));
  }
  if (in) {
    std::ostringstream rest;
    rest << in.rdbuf();
    data += rest.str();
  }
  if (in.bad()) throw IoError(path + ": read error");
  return data;
}

/// Raw polygon soup as read from a file, before triangulation.
struct Polygons {
  std::vector<double> xyz;           // 3 per vertex
  std::vector<int> index;            // concatenated polygon corners
  std::vector<int> start{0};         // polygon p is index[start[p] .. start[p+1])
  int vertices() const { return static_cast<int>(xyz.size() / 3); }
  int faces() const { return static_cast<int>(start.size()) - 1; }
};

/// A cursor over text, line by line, with number parsing that reports errors
/// with the line number.
class TextCursor {
 public:
  TextCursor(const std::string& text, const std::string& path) : text_(text), path_(path) {}

  /// Next non-empty, non-comment line (comments start with '#'); false at end.
  bool nextLine(std::string_view& line) {
    while (pos_ < text_.size()) {
      size_t end = text_.find('\n', pos_);
      if (end == std::string::npos) end = text_.size();
      std::string_view l(text_.data() + pos_, end - pos_);
      pos_ = end + 1;
      ++lineNo_;
      size_t hash = l.find('#');
      if (hash != std::string_view::npos) l = l.substr(0, hash);
      while (!l.empty() && std::isspace(static_cast<unsigned char>(l.back()))) l.remove_suffix(1);
      size_t b = 0;
      while (b < l.size() && std::isspace(static_cast<unsigned char>(l[b]))) ++b;
      l.remove_prefix(b);
      if (!l.empty()) {
        line = l;
        return true;
      }
    }
    return false;
  }
  int lineNo() const { return lineNo_; }
  size_t offset() const { return pos_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw IoError(path_ + ": line " + std::to_string(lineNo_) + ": " + what);
  }

 private:
  const std::string& text_;
  const std::string& path_;
  size_t pos_ = 0;
  int lineNo_ = 0;
};

/// Splits a line into whitespace-separated tokens.
void tokenize(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    size_t b = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
}

bool parseDouble(std::string_view s, double& v) {
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec == std::errc() && r.ptr == s.data() + s.size()) return true;
  // from_chars does not take a leading '+', nor "nan"/"inf" spellings some writers use.
  std::string tmp(s);
  char* end = nullptr;
  v = std::strtod(tmp.c_str(), &end);
  return end && *end == '\0' && !tmp.empty();
}

bool parseInt(std::string_view s, long long& v) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

/// A vertex index read as a number, for a message: it may be NaN or beyond
/// any integer type.
std::string indexText(double v) {
  if (std::isfinite(v) && std::abs(v) < 9e18) return std::to_string(static_cast<long long>(v));
  return std::to_string(v);
}

void requireText(const std::string& text, const std::string& path, const char* format) {
  if (text.find('\0') != std::string::npos)
    throw IoError(path + ": not a " + format + " file (contains binary data)");
}

// ---------------------------------------------------------------- OFF
// A declared count that the file's size cannot hold is refused before
// anything is allocated for it: past this check, a reader may reserve what
// the header announces.
void requireRoom(const std::string& path, const char* format, double needBytes, size_t haveBytes,
                 const std::string& declared) {
  if (needBytes > static_cast<double>(haveBytes) + 1)
    throw IoError(path + ": the " + format + " header declares " + declared + ", more than its " +
                  std::to_string(haveBytes) + " bytes can hold (truncated or corrupt file)");
}

Polygons readOff(const std::string& text, const std::string& path) {
  requireText(text, path, "OFF");
  TextCursor cur(text, path);
  std::string_view line;
  std::vector<std::string_view> tok;
  if (!cur.nextLine(line)) throw IoError(path + ": empty file");
  tokenize(line, tok);
  std::string head(tok[0]);
  // "OFF", "COFF", "NOFF", "STOFF", ... possibly followed on the same line by the counts.
  if (head.size() < 3 || head.compare(head.size() - 3, 3, "OFF") != 0)
    throw IoError(path + ": not an OFF file (the first line must start with OFF)");
  if (head.find('4') != std::string::npos || head.find('n') != std::string::npos)
    throw IoError(path + ": " + head + " (4D or n-dimensional OFF) is not supported");
  tok.erase(tok.begin());
  if (tok.empty()) {
    if (!cur.nextLine(line)) throw IoError(path + ": truncated: no vertex and face counts after OFF");
    tokenize(line, tok);
  }
  long long nv = 0, nf = 0;
  if (tok.size() < 2 || !parseInt(tok[0], nv) || !parseInt(tok[1], nf))
    cur.fail("expected the counts 'vertices faces edges'");
  if (nv < 0 || nf < 0) cur.fail("negative vertex or face count");
  if (nv > 200000000 || nf > 200000000) cur.fail("implausible vertex or face count");
  // A vertex line holds at least "0 0 0\n", a face line "3 0 1 2\n".
  requireRoom(path, "OFF", nv * 6 + nf * 8, text.size(), std::to_string(nv) + " vertices and " + std::to_string(nf) + " faces");
  Polygons p;
  p.xyz.reserve(3 * nv);
  for (long long i = 0; i < nv; ++i) {
    if (!cur.nextLine(line))
      throw IoError(path + ": truncated: expected " + std::to_string(nv) + " vertices, found " + std::to_string(i));
    tokenize(line, tok);
    double x, y, z;
    if (tok.size() < 3 || !parseDouble(tok[0], x) || !parseDouble(tok[1], y) || !parseDouble(tok[2], z))
      cur.fail("vertex " + std::to_string(i) + ": expected three coordinates");
    p.xyz.insert(p.xyz.end(), {x, y, z});
  }
  p.index.reserve(3 * nf);
  for (long long f = 0; f < nf; ++f) {
    if (!cur.nextLine(line))
      throw IoError(path + ": truncated: expected " + std::to_string(nf) + " faces, found " + std::to_string(f));
    tokenize(line, tok);
    long long n = 0;
    if (tok.empty() || !parseInt(tok[0], n)) cur.fail("face " + std::to_string(f) + ": expected a corner count");
    if (n < 3) cur.fail("face " + std::to_string(f) + " has " + std::to_string(n) + " corners (needs at least 3)");
    if (static_cast<long long>(tok.size()) - 1 < n)
      cur.fail("face " + std::to_string(f) + ": expected " + std::to_string(n) + " vertex indices");
    for (long long c = 1; c <= n; ++c) {
      long long v;
      if (!parseInt(tok[c], v)) cur.fail("face " + std::to_string(f) + ": bad vertex index '" + std::string(tok[c]) + "'");
      if (v < 0 || v >= nv)
        cur.fail("face " + std::to_string(f) + " refers to vertex " + std::to_string(v) + ", but there are " +
                 std::to_string(nv) + " vertices");
      p.index.push_back(static_cast<int>(v));
    }
    p.start.push_back(static_cast<int>(p.index.size()));
  }
  return p;
}

// ---------------------------------------------------------------- OBJ
Polygons readObj(const std::string& text, const std::string& path) {
  requireText(text, path, "OBJ");
  TextCursor cur(text, path);
  std::string_view line;
  std::vector<std::string_view> tok;
  Polygons p;
  std::vector<std::pair<int, std::vector<long long>>> faces;  // line number, raw indices
  while (cur.nextLine(line)) {
    tokenize(line, tok);
    if (tok[0] == "v") {
      double x, y, z;
      if (tok.size() < 4 || !parseDouble(tok[1], x) || !parseDouble(tok[2], y) || !parseDouble(tok[3], z))
        cur.fail("vertex: expected three coordinates");
      p.xyz.insert(p.xyz.end(), {x, y, z});
    } else if (tok[0] == "f") {
      if (tok.size() < 4) cur.fail("face with fewer than 3 corners");
      std::vector<long long> corners;
      for (size_t c = 1; c < tok.size(); ++c) {
        std::string_view s = tok[c].substr(0, tok[c].find('/'));
        long long v;
        if (!parseInt(s, v) || v == 0) cur.fail("bad vertex index '" + std::string(tok[c]) + "'");
        // Negative indices count back from the last vertex defined so far.
        if (v < 0) v = static_cast<long long>(p.vertices()) + v + 1;
        if (v < 1 || v > p.vertices())
          cur.fail("face refers to vertex " + std::string(s) + ", but " + std::to_string(p.vertices()) +
                   " vertices are defined before it");
        corners.push_back(v - 1);
      }
      for (long long v : corners) p.index.push_back(static_cast<int>(v));
      p.start.push_back(static_cast<int>(p.index.size()));
    }
    // vt, vn, g, o, usemtl, s, l, p, ...: not geometry we need.
  }
  return p;
}

// ---------------------------------------------------------------- PLY
enum class PlyType { I8, U8, I16, U16, I32, U32, F32, F64 };

PlyType plyType(std::string_view s, const std::string& path) {
  if (s == "char" || s == "int8") return PlyType::I8;
  if (s == "uchar" || s == "uint8") return PlyType::U8;
  if (s == "short" || s == "int16") return PlyType::I16;
  if (s == "ushort" || s == "uint16") return PlyType::U16;
  if (s == "int" || s == "int32") return PlyType::I32;
  if (s == "uint" || s == "uint32") return PlyType::U32;
  if (s == "float" || s == "float32") return PlyType::F32;
  if (s == "double" || s == "float64") return PlyType::F64;
  throw IoError(path + ": PLY header: unknown property type '" + std::string(s) + "'");
}

int plySize(PlyType t) {
  switch (t) {
    case PlyType::I8: case PlyType::U8: return 1;
    case PlyType::I16: case PlyType::U16: return 2;
    case PlyType::I32: case PlyType::U32: case PlyType::F32: return 4;
    case PlyType::F64: return 8;
  }
  return 0;
}

struct PlyProperty {
  std::string name;
  bool isList = false;
  PlyType countType = PlyType::U8, type = PlyType::F32;
};
struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> props;
};

// The fewest bytes the declared elements take: in binary, every scalar and
// every list's count; in ASCII, a digit and a separator per value.
void requirePlyRoom(const std::vector<PlyElement>& elements, bool ascii, size_t available, const std::string& path) {
  double need = 0;
  std::string counts;
  for (const auto& e : elements) {
    double each = 0;
    for (const auto& pr : e.props) each += ascii ? 2 : plySize(pr.isList ? pr.countType : pr.type);
    need += each * static_cast<double>(e.count);
    counts += (counts.empty() ? "" : " and ") + std::to_string(e.count) + " '" + e.name + "'";
  }
  requireRoom(path, "PLY", need, available, counts + " elements");
}

class BinaryReader {
 public:
  BinaryReader(const std::string& data, size_t pos, bool bigEndian, const std::string& path)
      : d_(data), pos_(pos), big_(bigEndian), path_(path) {}
  double read(PlyType t, const char* what) {
    const int n = plySize(t);
    if (pos_ + n > d_.size()) throw IoError(path_ + ": truncated binary PLY while reading " + what);
    unsigned char b[8];
    std::memcpy(b, d_.data() + pos_, n);
    pos_ += n;
    if (big_) std::reverse(b, b + n);
    switch (t) {
      case PlyType::I8: { int8_t v; std::memcpy(&v, b, 1); return v; }
      case PlyType::U8: return b[0];
      case PlyType::I16: { int16_t v; std::memcpy(&v, b, 2); return v; }
      case PlyType::U16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
      case PlyType::I32: { int32_t v; std::memcpy(&v, b, 4); return v; }
      case PlyType::U32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
      case PlyType::F32: { float v; std::memcpy(&v, b, 4); return v; }
      case PlyType::F64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0;
  }

 private:
  const std::string& d_;
  size_t pos_;
  bool big_;
  const std::string& path_;
};

Polygons readPly(const std::string& text, const std::string& path) {
  if (text.compare(0, 3, "ply") != 0) throw IoError(path + ": not a PLY file (missing 'ply' magic)");
  size_t headerEnd = text.find("end_header");
  if (headerEnd == std::string::npos) throw IoError(path + ": PLY header has no end_header");
  size_t dataStart = text.find('\n', headerEnd);
  if (dataStart == std::string::npos) throw IoError(path + ": truncated after end_header");
  ++dataStart;
  std::istringstream header(text.substr(0, headerEnd));
  std::string line, format;
  std::vector<PlyElement> elements;
  std::vector<std::string_view> tok;
  while (std::getline(header, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    tokenize(line, tok);
    if (tok.empty()) continue;
    if (tok[0] == "format") {
      if (tok.size() < 2) throw IoError(path + ": PLY header: format line without a format");
      format = std::string(tok[1]);
    } else if (tok[0] == "element") {
      long long n;
      if (tok.size() < 3 || !parseInt(tok[2], n) || n < 0)
        throw IoError(path + ": PLY header: bad element line '" + line + "'");
      elements.push_back({std::string(tok[1]), n, {}});
    } else if (tok[0] == "property") {
      if (elements.empty()) throw IoError(path + ": PLY header: property before any element");
      PlyProperty p;
      if (tok.size() >= 5 && tok[1] == "list") {
        p.isList = true;
        p.countType = plyType(tok[2], path);
        p.type = plyType(tok[3], path);
        p.name = std::string(tok[4]);
      } else if (tok.size() >= 3) {
        p.type = plyType(tok[1], path);
        p.name = std::string(tok[2]);
      } else {
        throw IoError(path + ": PLY header: bad property line '" + line + "'");
      }
      elements.back().props.push_back(p);
    }
  }
  const bool ascii = format == "ascii";
  const bool big = format == "binary_big_endian";
  if (!ascii && !big && format != "binary_little_endian")
    throw IoError(path + ": PLY header: unknown format '" + format + "'");

  Polygons p;
  long long nv = -1;
  for (const auto& e : elements) if (e.name == "vertex") nv = e.count;
  if (nv < 0) throw IoError(path + ": PLY has no vertex element");
  if (nv > std::numeric_limits<int>::max())
    throw IoError(path + ": PLY header: implausible vertex count " + std::to_string(nv));
  requirePlyRoom(elements, ascii, text.size() - dataStart, path);

  // Reading is the same for both encodings but for where values come from.
  std::unique_ptr<BinaryReader> bin;
  std::unique_ptr<TextCursor> cur;
  std::string body;
  if (ascii) {
    body = text.substr(dataStart);
    requireText(body, path, "ASCII PLY");
    cur = std::make_unique<TextCursor>(body, path);
  } else {
    bin = std::make_unique<BinaryReader>(text, dataStart, big, path);
  }
  std::vector<std::string_view> vals;
  size_t valPos = 0;
  std::string_view aline;
  auto nextValue = [&](PlyType t, const char* what) -> double {
    if (bin) return bin->read(t, what);
    while (valPos >= vals.size()) {
      if (!cur->nextLine(aline)) throw IoError(path + ": truncated ASCII PLY while reading " + std::string(what));
      tokenize(aline, vals);
      valPos = 0;
    }
    double v;
    if (!parseDouble(vals[valPos], v)) cur->fail(std::string("bad number '") + std::string(vals[valPos]) + "' in " + what);
    ++valPos;
    return v;
  };

  for (const auto& e : elements) {
    const bool isVertex = e.name == "vertex", isFace = e.name == "face";
    int ix = -1, iy = -1, iz = -1, iface = -1;
    for (size_t k = 0; k < e.props.size(); ++k) {
      if (e.props[k].name == "x") ix = static_cast<int>(k);
      if (e.props[k].name == "y") iy = static_cast<int>(k);
      if (e.props[k].name == "z") iz = static_cast<int>(k);
      if (e.props[k].isList && (e.props[k].name == "vertex_indices" || e.props[k].name == "vertex_index"))
        iface = static_cast<int>(k);
    }
    if (isVertex && (ix < 0 || iy < 0 || iz < 0)) throw IoError(path + ": PLY vertex element lacks x, y or z");
    if (isFace && iface < 0) throw IoError(path + ": PLY face element lacks a vertex_indices list");
    if (e.props.empty()) continue;  // nothing to read, however many
    if (isVertex) p.xyz.reserve(3 * e.count);  // bounded by requirePlyRoom
    for (long long i = 0; i < e.count; ++i) {
      double xyz[3] = {0, 0, 0};
      for (size_t k = 0; k < e.props.size(); ++k) {
        const auto& pr = e.props[k];
        if (pr.isList) {
          double n = nextValue(pr.countType, e.name.c_str());
          if (!(n >= 0 && n <= 1e6)) throw IoError(path + ": PLY " + e.name + " " + std::to_string(i) + ": bad list length");
          const int cnt = static_cast<int>(n);
          if (isFace && static_cast<int>(k) == iface) {
            if (cnt < 3)
              throw IoError(path + ": face " + std::to_string(i) + " has " + std::to_string(cnt) + " corners (needs at least 3)");
            for (int c = 0; c < cnt; ++c) {
              double v = nextValue(pr.type, "face");
              if (!(v >= 0 && v < static_cast<double>(nv)))
                throw IoError(path + ": face " + std::to_string(i) + " refers to vertex " + indexText(v) +
                              ", but there are " + std::to_string(nv) + " vertices");
              p.index.push_back(static_cast<int>(v));
            }
            p.start.push_back(static_cast<int>(p.index.size()));
          } else {
            for (int c = 0; c < cnt; ++c) nextValue(pr.type, e.name.c_str());
          }
        } else {
          double v = nextValue(pr.type, e.name.c_str());
          if (isVertex) {
            if (static_cast<int>(k) == ix) xyz[0] = v;
            if (static_cast<int>(k) == iy) xyz[1] = v;
            if (static_cast<int>(k) == iz) xyz[2] = v;
          }
        }
      }
      if (isVertex) p.xyz.insert(p.xyz.end(), {xyz[0], xyz[1], xyz[2]});
    }
  }
  return p;
}

// ---------------------------------------------------------------- STL
Polygons readStl(const std::string& data, const std::string& path) {
  Polygons p;
  bool binary = false;
  if (data.size() >= 84) {
    uint32_t n;
    std::memcpy(&n, data.data() + 80, 4);
    if (84 + 50ull * n == data.size()) binary = true;
  }
  if (binary) {
    uint32_t n;
    std::memcpy(&n, data.data() + 80, 4);
    p.xyz.reserve(9ull * n);
    for (uint32_t t = 0; t < n; ++t) {
      const char* rec = data.data() + 84 + 50ull * t;
      for (int c = 0; c < 3; ++c) {
        float v[3];
        std::memcpy(v, rec + 12 + 12 * c, 12);
        p.xyz.insert(p.xyz.end(), {double(v[0]), double(v[1]), double(v[2])});
        p.index.push_back(static_cast<int>(3 * t + c));
      }
      p.start.push_back(static_cast<int>(p.index.size()));
    }
    return p;
  }
  if (data.compare(0, 5, "solid") != 0) {
    if (data.size() >= 84) {
      uint32_t n;
      std::memcpy(&n, data.data() + 80, 4);
      throw IoError(path + ": not a valid STL: binary header says " + std::to_string(n) + " triangles (" +
                    std::to_string(84 + 50ull * n) + " bytes), file has " + std::to_string(data.size()) + " bytes");
    }
    throw IoError(path + ": not a valid STL (too short for binary, no 'solid' for ASCII)");
  }
  requireText(data, path, "ASCII STL");
  TextCursor cur(data, path);
  std::string_view line;
  std::vector<std::string_view> tok;
  int inFacet = 0;
  bool sawEnd = false;
  while (cur.nextLine(line)) {
    tokenize(line, tok);
    if (tok[0] == "vertex") {
      double x, y, z;
      if (tok.size() < 4 || !parseDouble(tok[1], x) || !parseDouble(tok[2], y) || !parseDouble(tok[3], z))
        cur.fail("vertex: expected three coordinates");
      p.xyz.insert(p.xyz.end(), {x, y, z});
      p.index.push_back(p.vertices() - 1);
      ++inFacet;
    } else if (tok[0] == "endfacet") {
      if (inFacet < 3) cur.fail("facet with fewer than 3 vertices");
      p.start.push_back(static_cast<int>(p.index.size()));
      inFacet = 0;
    } else if (tok[0] == "endsolid") {
      sawEnd = true;
    }
  }
  if (inFacet != 0) throw IoError(path + ": truncated: a facet is not closed by endfacet");
  if (!sawEnd && p.faces() == 0) throw IoError(path + ": not a valid ASCII STL (no facets, no endsolid)");
  return p;
}

Mesh triangulate(const Polygons& p, const std::string& path, const LoadOptions& options) {
  if (p.faces() == 0) throw IoError(path + ": empty mesh (no faces)");
  const int nv = p.vertices();
  for (int i = 0; i < nv; ++i)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(p.xyz[3 * i + c]))
        throw IoError(path + ": vertex " + std::to_string(i) + " has a non-finite coordinate (NaN or infinity)");
  // Merge bit-identical vertices so adjacency is found on soups.
  std::vector<int> remap(nv);
  std::vector<double> xyz;
  if (options.mergeDuplicateVertices) {
    struct Key {
      std::array<uint64_t, 3> b;
      bool operator==(const Key& o) const { return b == o.b; }
    };
    struct KeyHash {
      size_t operator()(const Key& k) const {
        return k.b[0] * 0x9E3779B97F4A7C15ull ^ (k.b[1] * 0xC2B2AE3D27D4EB4Full + (k.b[2] << 1));
      }
    };
    std::unordered_map<Key, int, KeyHash> seen;
    seen.reserve(nv * 2);
    xyz.reserve(p.xyz.size());
    for (int i = 0; i < nv; ++i) {
      Key k;
      for (int c = 0; c < 3; ++c) {
        double v = p.xyz[3 * i + c];
        if (v == 0) v = 0;  // -0 and +0 are the same point
        std::memcpy(&k.b[c], &v, 8);
      }
      auto [it, inserted] = seen.emplace(k, static_cast<int>(xyz.size() / 3));
      if (inserted) xyz.insert(xyz.end(), p.xyz.begin() + 3 * i, p.xyz.begin() + 3 * i + 3);
      remap[i] = it->second;
    }
  } else {
    xyz = p.xyz;
    for (int i = 0; i < nv; ++i) remap[i] = i;
  }
  Mesh m;
  m.source = path;
  m.V.resize(static_cast<Eigen::Index>(xyz.size() / 3), 3);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i)
    for (int c = 0; c < 3; ++c) m.V(i, c) = xyz[3 * i + c];
  size_t tris = 0;
  for (int f = 0; f < p.faces(); ++f) tris += p.start[f + 1] - p.start[f] - 2;
  m.F.resize(static_cast<Eigen::Index>(tris), 3);
  m.inputFace.resize(static_cast<Eigen::Index>(tris));
  Eigen::Index t = 0;
  for (int f = 0; f < p.faces(); ++f) {
    const int b = p.start[f], n = p.start[f + 1] - b;
    // Fan triangulation: fine for the convex polygons mesh files hold.
    for (int c = 1; c + 1 < n; ++c, ++t) {
      m.F(t, 0) = remap[p.index[b]];
      m.F(t, 1) = remap[p.index[b + c]];
      m.F(t, 2) = remap[p.index[b + c + 1]];
      m.inputFace[t] = f;
    }
  }
  m.inputFaceCount = p.faces();
  for (int f = 0; f < p.faces(); ++f) m.defects.largestFace = std::max(m.defects.largestFace, p.start[f + 1] - p.start[f]);
  cleanMesh(m);
  return m;
}

// Each glTF triangle is an input face.
Polygons fromTriangles(const detail::TriangleSoup& soup) {
  Polygons p;
  p.xyz = soup.xyz;
  p.index = soup.triangles;
  p.start.reserve(soup.triangles.size() / 3 + 1);
  for (size_t t = 0; t < soup.triangles.size() / 3; ++t) p.start.push_back(static_cast<int>(3 * (t + 1)));
  return p;
}

}  // namespace

Mesh loadMesh(const std::string& path, const LoadOptions& options) {
  const std::string ext = lowerExtension(path);
  if (ext == ".gltf" || ext == ".glb") {
    requireReadableFile(path);  // the same messages as every format's
    return triangulate(fromTriangles(detail::readGltf(path)), path, options);
  }
  if (ext != ".off" && ext != ".obj" && ext != ".ply" && ext != ".stl")
    throw IoError(path + ": unknown mesh extension '" + ext + "' (expected .off, .obj, .ply, .stl, .gltf or .glb)");
  return parseMesh(readWholeFile(path), ext, path, options);
}

Mesh parseMesh(const std::string& data, const std::string& extension, const std::string& source,
               const LoadOptions& options) {
  std::string ext = extension;
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (!ext.empty() && ext[0] != '.') ext.insert(ext.begin(), '.');
  if (ext == ".gltf" || ext == ".glb")
    return triangulate(fromTriangles(detail::parseGltf(data, ext == ".glb", source)), source, options);
  if (ext != ".off" && ext != ".obj" && ext != ".ply" && ext != ".stl")
    throw IoError(source + ": unknown mesh format '" + extension + "' (expected .off, .obj, .ply, .stl, .gltf or .glb)");
  if (data.empty()) throw IoError(source + ": empty file");
  Polygons p;
  if (ext == ".off") p = readOff(data, source);
  else if (ext == ".obj") p = readObj(data, source);
  else if (ext == ".ply") p = readPly(data, source);
  else p = readStl(data, source);
  return triangulate(p, source, options);
}

namespace {
template <typename T>
void putBinary(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

std::string fmtDouble(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
}  // namespace

void saveMesh(const Mesh& mesh, const std::string& path, MeshFormat format,
              const Eigen::Matrix<unsigned char, Eigen::Dynamic, 3>* colors) {
  requireGeometry(mesh, "saveMesh");
  if (colors && colors->rows() != mesh.F.rows())
    throw InvalidInput(path + ": " + std::to_string(colors->rows()) + " face colours for " +
                       std::to_string(mesh.F.rows()) + " triangles");
  std::string out;
  const Eigen::MatrixXd P = filePositions(mesh);  // written in the file's units
  const Eigen::Index nv = P.rows(), nf = mesh.F.rows();
  auto vtx = [&](Eigen::Index i) { return fmtDouble(P(i, 0)) + " " + fmtDouble(P(i, 1)) + " " + fmtDouble(P(i, 2)); };
  switch (format) {
    case MeshFormat::Off:
      out = "OFF\n" + std::to_string(nv) + " " + std::to_string(nf) + " 0\n";
      for (Eigen::Index i = 0; i < nv; ++i) out += vtx(i) + "\n";
      for (Eigen::Index f = 0; f < nf; ++f)
        out += "3 " + std::to_string(mesh.F(f, 0)) + " " + std::to_string(mesh.F(f, 1)) + " " + std::to_string(mesh.F(f, 2)) + "\n";
      break;
    case MeshFormat::Obj:
      for (Eigen::Index i = 0; i < nv; ++i) out += "v " + vtx(i) + "\n";
      for (Eigen::Index f = 0; f < nf; ++f)
        out += "f " + std::to_string(mesh.F(f, 0) + 1) + " " + std::to_string(mesh.F(f, 1) + 1) + " " +
               std::to_string(mesh.F(f, 2) + 1) + "\n";
      break;
    case MeshFormat::PlyAscii:
    case MeshFormat::PlyBinary: {
      const bool bin = format == MeshFormat::PlyBinary;
      out = std::string("ply\nformat ") + (bin ? "binary_little_endian" : "ascii") + " 1.0\ncomment written by coseg\n";
      out += "element vertex " + std::to_string(nv) + "\nproperty float x\nproperty float y\nproperty float z\n";
      out += "element face " + std::to_string(nf) + "\nproperty list uchar int vertex_indices\n";
      if (colors) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
      out += "end_header\n";
      if (bin) {
        static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "binary PLY writer assumes little endian");
        out.reserve(out.size() + nv * 12 + nf * 16);
        for (Eigen::Index i = 0; i < nv; ++i)
          for (int c = 0; c < 3; ++c) putBinary<float>(out, static_cast<float>(P(i, c)));
        for (Eigen::Index f = 0; f < nf; ++f) {
          putBinary<uint8_t>(out, 3);
          for (int c = 0; c < 3; ++c) putBinary<int32_t>(out, mesh.F(f, c));
          if (colors)
            for (int c = 0; c < 3; ++c) putBinary<uint8_t>(out, (*colors)(f, c));
        }
      } else {
        for (Eigen::Index i = 0; i < nv; ++i) out += vtx(i) + "\n";
        for (Eigen::Index f = 0; f < nf; ++f) {
          out += "3 " + std::to_string(mesh.F(f, 0)) + " " + std::to_string(mesh.F(f, 1)) + " " + std::to_string(mesh.F(f, 2));
          if (colors)
            for (int c = 0; c < 3; ++c) out += " " + std::to_string(int((*colors)(f, c)));
          out += "\n";
        }
      }
      break;
    }
    case MeshFormat::StlAscii:
    case MeshFormat::StlBinary: {
      const bool bin = format == MeshFormat::StlBinary;
      if (bin) {
        out.assign(80, '\0');
        std::memcpy(out.data(), "coseg binary STL", 16);
        putBinary<uint32_t>(out, static_cast<uint32_t>(nf));
      } else {
        out = "solid coseg\n";
      }
      for (Eigen::Index f = 0; f < nf; ++f) {
        // The unit frame is a uniform scale and a shift: the same normal.
        Eigen::Vector3d p0 = mesh.V.row(mesh.F(f, 0)), p1 = mesh.V.row(mesh.F(f, 1)), p2 = mesh.V.row(mesh.F(f, 2));
        Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);
        if (n.norm() > 0) n.normalize();
        if (bin) {
          for (int c = 0; c < 3; ++c) putBinary<float>(out, static_cast<float>(n[c]));
          for (int k = 0; k < 3; ++k)
            for (int c = 0; c < 3; ++c) putBinary<float>(out, static_cast<float>(P(mesh.F(f, k), c)));
          putBinary<uint16_t>(out, 0);
        } else {
          out += "facet normal " + fmtDouble(n[0]) + " " + fmtDouble(n[1]) + " " + fmtDouble(n[2]) + "\n outer loop\n";
          for (int k = 0; k < 3; ++k) out += "  vertex " + vtx(mesh.F(f, k)) + "\n";
          out += " endloop\nendfacet\n";
        }
      }
      if (!bin) out += "endsolid coseg\n";
      break;
    }
  }
  writeFileAtomically(path, out);
}

}  // namespace coseg
