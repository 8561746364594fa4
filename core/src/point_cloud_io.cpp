// PCD and PLY readers: header parsing, ascii and little-endian binary bodies, x/y/z extraction.
#include "pivot/point_cloud_io.hpp"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace pivot {
namespace {

using logs::Status;

static_assert(std::endian::native == std::endian::little, "binary readers assume little-endian");

// Splits the bytes into lines, tracking the 1-based line number and the offset after the line.
class LineReader {
 public:
  explicit LineReader(std::string_view bytes) : bytes_(bytes) {}
  bool next(std::string_view& line) {
    if (pos_ >= bytes_.size()) return false;
    const std::size_t end = bytes_.find('\n', pos_);
    const std::size_t stop = end == std::string_view::npos ? bytes_.size() : end;
    line = bytes_.substr(pos_, stop - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end == std::string_view::npos ? bytes_.size() : end + 1;
    ++line_;
    return true;
  }
  [[nodiscard]] int line() const { return line_; }
  [[nodiscard]] std::size_t offset() const { return pos_; }

 private:
  std::string_view bytes_;
  std::size_t pos_ = 0;
  int line_ = 0;
};

std::vector<std::string_view> tokens(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    const std::size_t b = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
  return out;
}

bool to_int(std::string_view s, std::int64_t& v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Decimal floats including nan/inf spellings (from_chars accepts "nan", "inf", "-inf").
bool to_double(std::string_view s, double& v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Bytes that are not printable ASCII become \xNN, so an error never echoes raw binary or breaks
// its line.
std::string printable(std::string_view text) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (unsigned char c : text) {
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

// A token from the file, quoted and cut to 40 bytes for an error message.
std::string q(std::string_view token) {
  constexpr std::size_t kMax = 40;
  // Appended piece by piece: GCC 12 at -O3 misreads `"'" + std::string(...)` as an overlapping
  // copy (-Wrestrict, a known false positive) and -Werror stops the Release build.
  std::string out = "'";
  out.append(token.substr(0, kMax));
  if (token.size() <= kMax) return out += "'";
  out += "...' (";
  out += std::to_string(token.size());
  out += " bytes)";
  return out;
}

Status at_line(const std::string& name, int line, const std::string& what) {
  return Status::error(name + ": line " + std::to_string(line) + ": " + printable(what));
}
Status at_offset(const std::string& name, std::size_t offset, const std::string& what) {
  return Status::error(name + ": byte offset " + std::to_string(offset) + ": " + printable(what));
}

// Points to reserve: what the header declares, but no more than the bytes left could hold.
std::size_t reservable(std::int64_t declared, std::size_t bytes_left, std::size_t min_point_bytes) {
  const std::size_t fit = bytes_left / std::max<std::size_t>(min_point_bytes, 1) + 1;
  return std::min<std::size_t>(static_cast<std::size_t>(std::max<std::int64_t>(declared, 0)), fit);
}

// The largest point (PCD) or entry (PLY) read, and the largest width or height.
constexpr std::int64_t kMaxPointBytes = 1 << 20;
constexpr std::int64_t kMaxDimension = INT32_MAX;

double read_float(const char* p, int size) {
  if (size == 4) {
    float f;
    std::memcpy(&f, p, 4);
    return f;
  }
  double d;
  std::memcpy(&d, p, 8);
  return d;
}

void keep(double x, double y, double z, std::vector<Eigen::Vector3f>& points, CloudFileInfo& info) {
  if (std::isfinite(x) && std::isfinite(y) && std::isfinite(z))
    points.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  else
    ++info.dropped_non_finite;
}

// ---- PCD ----

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
  int offset = 0;  // bytes into a binary point
  int column = 0;  // first token of an ascii point
};

}  // namespace

Status parse_pcd(std::string_view bytes, const std::string& name,
                 std::vector<Eigen::Vector3f>& points, CloudFileInfo& info) {
  points.clear();
  info = CloudFileInfo{};
  LineReader lines(bytes);
  std::vector<PcdField> fields;
  std::int64_t width = -1, height = 1, declared = -1;
  std::string data;
  std::string_view line;
  while (data.empty()) {
    if (!lines.next(line))
      return at_line(name, lines.line() + 1, "file ends in the header (no DATA line)");
    const std::vector<std::string_view> t = tokens(line);
    if (t.empty() || t[0][0] == '#') continue;
    const std::string key(t[0]);
    const auto need_same_count = [&](const char* what) -> Status {
      if (t.size() - 1 != fields.size())
        return at_line(name, lines.line(),
                       std::string(what) + " has " + std::to_string(t.size() - 1) +
                           " entries for " + std::to_string(fields.size()) + " FIELDS");
      return Status::ok();
    };
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS" || key == "COLUMNS") {
      fields.clear();
      for (std::size_t i = 1; i < t.size(); ++i) fields.push_back(PcdField{std::string(t[i])});
    } else if (key == "SIZE") {
      PIVOT_RETURN_IF_ERROR(need_same_count("SIZE"));
      for (std::size_t i = 1; i < t.size(); ++i) {
        std::int64_t s = 0;
        if (!to_int(t[i], s) || (s != 1 && s != 2 && s != 4 && s != 8))
          return at_line(name, lines.line(), "SIZE " + q(t[i]) + " is not 1, 2, 4 or 8");
        fields[i - 1].size = static_cast<int>(s);
      }
    } else if (key == "TYPE") {
      PIVOT_RETURN_IF_ERROR(need_same_count("TYPE"));
      for (std::size_t i = 1; i < t.size(); ++i) {
        if (t[i].size() != 1 || std::string_view("IUF").find(t[i][0]) == std::string_view::npos)
          return at_line(name, lines.line(), "TYPE " + q(t[i]) + " is not I, U or F");
        fields[i - 1].type = t[i][0];
      }
    } else if (key == "COUNT") {
      PIVOT_RETURN_IF_ERROR(need_same_count("COUNT"));
      for (std::size_t i = 1; i < t.size(); ++i) {
        std::int64_t c = 0;
        if (!to_int(t[i], c) || c < 1 || c > 1'000'000)
          return at_line(name, lines.line(),
                         "COUNT " + q(t[i]) + " is not an integer from 1 to 1000000");
        fields[i - 1].count = static_cast<int>(c);
      }
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::int64_t v = 0;
      if (t.size() != 2 || !to_int(t[1], v) || v < 0)
        return at_line(name, lines.line(), key + " needs one non-negative integer");
      if (key != "POINTS" && v > kMaxDimension)
        return at_line(
            name, lines.line(),
            key + " " + std::to_string(v) + " is larger than " + std::to_string(kMaxDimension));
      (key == "WIDTH" ? width : key == "HEIGHT" ? height : declared) = v;
    } else if (key == "DATA") {
      if (t.size() != 2) return at_line(name, lines.line(), "DATA needs one word");
      data = std::string(t[1]);
      if (data == "binary_compressed")
        return at_line(name, lines.line(), "DATA binary_compressed is not supported");
      if (data != "ascii" && data != "binary")
        return at_line(name, lines.line(), "DATA " + q(data) + " is not ascii or binary");
    } else {
      return at_line(name, lines.line(), "unknown header keyword " + q(key));
    }
  }
  // Layout and the x, y, z fields.
  std::int64_t offset = 0, column = 0;
  int xyz[3] = {-1, -1, -1};
  for (std::size_t i = 0; i < fields.size(); ++i) {
    PcdField& f = fields[i];
    f.offset = static_cast<int>(offset);
    f.column = static_cast<int>(column);
    offset += std::int64_t{f.size} * f.count;
    column += f.count;
    if (offset > kMaxPointBytes)
      return at_line(name, lines.line(),
                     "FIELDS make a point of more than " + std::to_string(kMaxPointBytes) +
                         " bytes (at field " + q(f.name) + ")");
    const int k = f.name == "x" ? 0 : f.name == "y" ? 1 : f.name == "z" ? 2 : -1;
    if (k < 0) continue;
    if (f.type != 'F' || (f.size != 4 && f.size != 8) || f.count != 1)
      return at_line(name, lines.line(),
                     "field " + f.name + " must be TYPE F, SIZE 4 or 8, COUNT 1 (is " +
                         std::string(1, f.type) + std::to_string(f.size) + " x" +
                         std::to_string(f.count) + ")");
    xyz[k] = static_cast<int>(i);
  }
  if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)
    return at_line(name, lines.line(), "FIELDS lack x, y or z");
  if (width < 0 && declared < 0)
    return at_line(name, lines.line(), "the header has neither WIDTH nor POINTS before DATA");
  if (height == 0) return at_line(name, lines.line(), "HEIGHT is 0 (an unorganized cloud has 1)");
  if (width < 0) {
    if (declared % height != 0)
      return at_line(name, lines.line(),
                     "POINTS " + std::to_string(declared) + " is not a multiple of HEIGHT " +
                         std::to_string(height));
    width = declared / height;
  }
  std::int64_t area = 0;
  if (__builtin_mul_overflow(width, height, &area))
    return at_line(name, lines.line(),
                   "WIDTH x HEIGHT = " + std::to_string(width) + " x " + std::to_string(height) +
                       " overflows a 64-bit count");
  if (declared < 0) declared = area;
  if (area != declared)
    return at_line(
        name, lines.line(),
        "WIDTH x HEIGHT = " + std::to_string(area) + " but POINTS " + std::to_string(declared));
  info.format = "pcd " + data;
  info.declared = declared;
  info.width = static_cast<int>(width);
  info.height = static_cast<int>(height);
  const std::size_t start = lines.offset();
  const std::size_t left = bytes.size() - start;
  const std::size_t point_bytes = static_cast<std::size_t>(offset);
  points.reserve(reservable(declared, left, data == "binary" ? point_bytes : 2 * column));
  if (data == "binary") {
    if (point_bytes == 0 || static_cast<std::uint64_t>(declared) > left / point_bytes)
      return at_offset(name, bytes.size(),
                       "binary data ends after " +
                           std::to_string(point_bytes ? left / point_bytes : 0) + " of " +
                           std::to_string(declared) + " points (" + std::to_string(offset) +
                           " bytes each)");
    for (std::int64_t p = 0; p < declared; ++p) {
      const char* base = bytes.data() + start + static_cast<std::size_t>(p) * point_bytes;
      double v[3];
      for (int k = 0; k < 3; ++k)
        v[k] = read_float(base + fields[xyz[k]].offset, fields[xyz[k]].size);
      keep(v[0], v[1], v[2], points, info);
    }
    return Status::ok();
  }
  for (std::int64_t p = 0; p < declared; ++p) {
    if (!lines.next(line))
      return at_line(
          name, lines.line() + 1,
          "file ends after " + std::to_string(p) + " of " + std::to_string(declared) + " points");
    const std::vector<std::string_view> t = tokens(line);
    if (static_cast<int>(t.size()) != column)
      return at_line(name, lines.line(),
                     "point has " + std::to_string(t.size()) + " values, the FIELDS need " +
                         std::to_string(column));
    double v[3];
    for (int k = 0; k < 3; ++k) {
      const std::string_view s = t[fields[xyz[k]].column];
      if (!to_double(s, v[k]))
        return at_line(name, lines.line(),
                       q(s) + " is not a number (field " + fields[xyz[k]].name + ")");
    }
    keep(v[0], v[1], v[2], points, info);
  }
  return Status::ok();
}

// ---- PLY ----

namespace {

int ply_type_size(std::string_view t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32")
    return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

bool ply_is_float(std::string_view t) {
  return t == "float" || t == "float32" || t == "double" || t == "float64";
}

// An unsigned or signed integer of the given PLY type at p (little-endian), as a count.
std::int64_t read_count(const char* p, std::string_view type) {
  const int size = ply_type_size(type);
  std::uint64_t u = 0;
  std::memcpy(&u, p, static_cast<std::size_t>(size));
  const bool is_signed = type[0] != 'u';
  if (is_signed && size < 8 && (u >> (8 * size - 1)) & 1) return -1;  // negative count
  return static_cast<std::int64_t>(u);
}

struct PlyProperty {
  std::string name, type;
  bool list = false;
  std::string count_type;  // list only
};

struct PlyElement {
  std::string name;
  std::int64_t count = 0;
  std::vector<PlyProperty> properties;
};

}  // namespace

Status parse_ply(std::string_view bytes, const std::string& name,
                 std::vector<Eigen::Vector3f>& points, CloudFileInfo& info) {
  points.clear();
  info = CloudFileInfo{};
  LineReader lines(bytes);
  std::string_view line;
  if (!lines.next(line) || line != "ply")
    return at_line(name, 1, "not a PLY file (the first line is not 'ply')");
  std::string format;
  std::vector<PlyElement> elements;
  for (;;) {
    if (!lines.next(line)) return at_line(name, lines.line(), "file ends in the header");
    const std::vector<std::string_view> t = tokens(line);
    if (t.empty()) continue;
    if (t[0] == "end_header") break;
    if (t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "format") {
      if (t.size() != 3) return at_line(name, lines.line(), "format needs a type and a version");
      format = std::string(t[1]);
      if (format == "binary_big_endian")
        return at_line(name, lines.line(), "format binary_big_endian is not supported");
      if (format != "ascii" && format != "binary_little_endian")
        return at_line(name, lines.line(), "unknown format " + q(format));
    } else if (t[0] == "element") {
      std::int64_t n = 0;
      if (t.size() != 3 || !to_int(t[2], n) || n < 0)
        return at_line(name, lines.line(), "element needs a name and a non-negative count");
      elements.push_back(PlyElement{std::string(t[1]), n, {}});
    } else if (t[0] == "property") {
      if (elements.empty()) return at_line(name, lines.line(), "property before any element");
      PlyProperty p;
      if (t.size() == 5 && t[1] == "list") {
        p.list = true;
        p.count_type = std::string(t[2]);
        p.type = std::string(t[3]);
        p.name = std::string(t[4]);
        if (ply_type_size(p.count_type) == 0 || ply_is_float(p.count_type))
          return at_line(name, lines.line(), "list count type " + q(p.count_type) + " is invalid");
      } else if (t.size() == 3) {
        p.type = std::string(t[1]);
        p.name = std::string(t[2]);
      } else {
        return at_line(name, lines.line(), "property needs a type and a name");
      }
      if (ply_type_size(p.type) == 0)
        return at_line(name, lines.line(), "unknown property type " + q(p.type));
      elements.back().properties.push_back(p);
    } else {
      return at_line(name, lines.line(), "unknown header keyword " + q(t[0]));
    }
  }
  if (format.empty()) return at_line(name, lines.line(), "header has no format line");
  const auto vertex = std::find_if(elements.begin(), elements.end(),
                                   [](const PlyElement& e) { return e.name == "vertex"; });
  if (vertex == elements.end()) return at_line(name, lines.line(), "header has no vertex element");
  int xyz[3] = {-1, -1, -1};
  for (std::size_t i = 0; i < vertex->properties.size(); ++i) {
    const PlyProperty& p = vertex->properties[i];
    const int k = p.name == "x" ? 0 : p.name == "y" ? 1 : p.name == "z" ? 2 : -1;
    if (k < 0) continue;
    if (p.list || !ply_is_float(p.type))
      return at_line(name, lines.line(),
                     "vertex property " + p.name + " is " + (p.list ? "a list" : p.type) +
                         ", not float or double");
    xyz[k] = static_cast<int>(i);
  }
  if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)
    return at_line(name, lines.line(), "vertex element lacks x, y or z");
  // Every entry takes at least a byte (binary: its fixed-size properties; ascii: a line), so no
  // element can have more entries than there are bytes after the header.
  const std::size_t left = bytes.size() - lines.offset();
  for (const PlyElement& e : elements) {
    std::int64_t entry_bytes = 0;
    for (const PlyProperty& p : e.properties)
      entry_bytes += ply_type_size(p.list ? p.count_type : p.type);
    if (entry_bytes > kMaxPointBytes)
      return at_line(name, lines.line(),
                     "element " + q(e.name) + " has entries of more than " +
                         std::to_string(kMaxPointBytes) + " bytes");
    const std::size_t min_bytes = format == "ascii" ? 1 : static_cast<std::size_t>(entry_bytes);
    if (e.count > 0 && min_bytes == 0)
      return at_line(name, lines.line(),
                     "element " + q(e.name) + " declares " + std::to_string(e.count) +
                         " entries but no properties");
    if (e.count > 0 && static_cast<std::uint64_t>(e.count) > left / min_bytes)
      return at_line(name, lines.line(),
                     "element " + q(e.name) + " declares " + std::to_string(e.count) +
                         " entries of at least " + std::to_string(min_bytes) +
                         " bytes, more than the " + std::to_string(left) +
                         " bytes after the header hold");
  }
  if (vertex->count > kMaxDimension)
    return at_line(name, lines.line(),
                   "vertex count " + std::to_string(vertex->count) + " is larger than " +
                       std::to_string(kMaxDimension));
  info.format = "ply " + format;
  info.declared = vertex->count;
  info.width = static_cast<int>(vertex->count);
  points.reserve(reservable(vertex->count, left, 1));

  if (format == "ascii") {
    for (const PlyElement& e : elements) {
      for (std::int64_t r = 0; r < e.count; ++r) {
        if (!lines.next(line))
          return at_line(name, lines.line() + 1,
                         "file ends after " + std::to_string(r) + " of " + std::to_string(e.count) +
                             " " + e.name + " entries");
        if (&e != &*vertex) continue;
        const std::vector<std::string_view> t = tokens(line);
        double v[3] = {0, 0, 0};
        std::size_t col = 0;
        for (std::size_t i = 0; i < e.properties.size(); ++i) {
          if (col >= t.size()) return at_line(name, lines.line(), "vertex has too few values");
          if (e.properties[i].list) {
            std::int64_t n = 0;
            if (!to_int(t[col], n) || n < 0)
              return at_line(name, lines.line(), "list count " + q(t[col]) + " is bad");
            col += 1 + static_cast<std::size_t>(n);
            continue;
          }
          for (int k = 0; k < 3; ++k)
            if (xyz[k] == static_cast<int>(i) && !to_double(t[col], v[k]))
              return at_line(name, lines.line(),
                             q(t[col]) + " is not a number (vertex " + e.properties[i].name + ")");
          ++col;
        }
        if (col != t.size())
          return at_line(name, lines.line(),
                         "vertex has " + std::to_string(t.size()) + " values, expected " +
                             std::to_string(col));
        keep(v[0], v[1], v[2], points, info);
      }
      if (&e == &*vertex) return Status::ok();
    }
    return Status::ok();
  }
  // Binary little-endian: elements in order, list properties read their counts.
  std::size_t pos = lines.offset();
  const auto ends = [&](const PlyElement& e, std::int64_t r) {
    return at_offset(
        name, bytes.size(),
        "file ends inside " + e.name + " " + std::to_string(r) + " of " + std::to_string(e.count));
  };
  for (const PlyElement& e : elements) {
    const bool is_vertex = &e == &*vertex;
    for (std::int64_t r = 0; r < e.count; ++r) {
      double v[3] = {0, 0, 0};
      for (std::size_t i = 0; i < e.properties.size(); ++i) {
        const PlyProperty& p = e.properties[i];
        const std::size_t size = static_cast<std::size_t>(ply_type_size(p.type));
        if (p.list) {
          const std::size_t cs = static_cast<std::size_t>(ply_type_size(p.count_type));
          if (bytes.size() - pos < cs) return ends(e, r);
          const std::int64_t n = read_count(bytes.data() + pos, p.count_type);
          if (n < 0) return at_offset(name, pos, "negative list count in " + e.name);
          pos += cs;
          if ((bytes.size() - pos) / size < static_cast<std::size_t>(n)) return ends(e, r);
          pos += static_cast<std::size_t>(n) * size;
          continue;
        }
        if (bytes.size() - pos < size) return ends(e, r);
        for (int k = 0; k < 3; ++k)
          if (is_vertex && xyz[k] == static_cast<int>(i))
            v[k] = read_float(bytes.data() + pos, static_cast<int>(size));
        pos += size;
      }
      if (is_vertex) keep(v[0], v[1], v[2], points, info);
    }
    if (is_vertex) return Status::ok();
  }
  return Status::ok();
}

Status read_point_cloud_file(const std::string& path, std::vector<Eigen::Vector3f>& points,
                             CloudFileInfo& info) {
  std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext != ".pcd" && ext != ".ply") return Status::error(path + ": not a .pcd or .ply file");
  // Only regular files (a device file would be read until memory runs out), up to 4 GiB.
  constexpr std::uintmax_t kMaxCloudFileBytes = std::uintmax_t{1} << 32;
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(status)) {
    if (!std::filesystem::is_regular_file(status))
      return Status::error(path + ": not a regular file");
    if (std::filesystem::file_size(path, ec) > kMaxCloudFileBytes)
      return Status::error(path + ": larger than " + std::to_string(kMaxCloudFileBytes) + " bytes");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::error(path + ": cannot open");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (!in.good() && !in.eof()) return Status::error(path + ": read error");
  const std::string bytes = buffer.str();
  return ext == ".pcd" ? parse_pcd(bytes, path, points, info)
                       : parse_ply(bytes, path, points, info);
}

}  // namespace pivot
