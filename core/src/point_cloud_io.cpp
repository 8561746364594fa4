// PCD and PLY readers: header parsing, ascii, little-endian binary and LZF-compressed bodies, x/y/z
// extraction.
#include "pivot/point_cloud_io.hpp"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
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

bool is_blank(std::string_view line) {
  return std::all_of(line.begin(), line.end(),
                     [](unsigned char c) { return std::isspace(c) != 0; });
}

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

std::string n(std::uint64_t v) { return std::to_string(v); }
std::string bytes_n(std::uint64_t v) { return n(v) + (v == 1 ? " byte" : " bytes"); }

// A finite value that a float (pivot's point type) cannot hold: it would round to infinity (the
// bound is half a float ulp past FLT_MAX, so FLT_MAX written with 9 digits still reads).
bool beyond_float(double v) { return std::isfinite(v) && std::abs(v) >= 0x1.ffffffp127; }

std::string beyond_float_message(const std::string& axis, double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.6g", v);
  return axis + " = " + text + " is out of range for a float, pivot's point type";
}

// A coordinate of an ascii file: "" when read (the nan and inf spellings included), else why not.
std::string read_coordinate(std::string_view s, double& v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ptr != s.data() + s.size() ||
      (r.ec != std::errc() && r.ec != std::errc::result_out_of_range))
    return q(s) + " is not a number";
  if (r.ec == std::errc::result_out_of_range) return q(s) + " is out of range for a double";
  if (beyond_float(v)) return q(s) + " is out of range for a float, pivot's point type";
  return "";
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

// Keeps a point whose coordinates are finite and within float range (callers check the range);
// counts one with a NaN or infinite coordinate.
void keep(const double (&v)[3], std::vector<Eigen::Vector3f>& points, CloudFileInfo& info) {
  if (std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]))
    points.emplace_back(static_cast<float>(v[0]), static_cast<float>(v[1]),
                        static_cast<float>(v[2]));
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

// What the header says about the body: the fields, where x, y and z are, how many points.
struct PcdLayout {
  std::vector<PcdField> fields;
  int xyz[3] = {-1, -1, -1};  // indices into fields
  std::int64_t declared = 0;
  std::size_t point_bytes = 0;  // a binary point, every field
  int columns = 0;              // tokens of an ascii point
};

// The largest uncompressed body of a binary_compressed PCD (also held to declared points times
// the point's bytes, and to what LZF can expand the compressed bytes to).
constexpr std::uint64_t kMaxDecompressedBytes = std::uint64_t{1} << 30;
// LZF's largest expansion: a 3-byte back-reference writes at most 7 + 255 + 2 = 264 bytes.
constexpr std::uint64_t kMaxLzfRatio = 88;

Status read_pcd_ascii(LineReader& lines, const PcdLayout& layout, const std::string& name,
                      std::vector<Eigen::Vector3f>& points, CloudFileInfo& info) {
  std::string_view line;
  const std::vector<PcdField>& fields = layout.fields;
  for (std::int64_t p = 0; p < layout.declared; ++p) {
    if (!lines.next(line))
      return at_line(name, lines.line() + 1,
                     "file ends after " + std::to_string(p) + " of " +
                         std::to_string(layout.declared) + " points");
    const std::vector<std::string_view> t = tokens(line);
    if (static_cast<int>(t.size()) != layout.columns)
      return at_line(name, lines.line(),
                     "point has " + std::to_string(t.size()) + " values, the FIELDS need " +
                         std::to_string(layout.columns));
    double v[3];
    for (int k = 0; k < 3; ++k) {
      const PcdField& f = fields[layout.xyz[k]];
      const std::string why = read_coordinate(t[f.column], v[k]);
      if (!why.empty()) return at_line(name, lines.line(), why + " (field " + f.name + ")");
    }
    keep(v, points, info);
  }
  // Points past the declared count: the header undercounts, or files were joined.
  int first_extra = 0;
  std::int64_t extra = 0;
  while (lines.next(line)) {
    if (is_blank(line)) continue;
    if (extra++ == 0) first_extra = lines.line();
  }
  if (extra > 0)
    return at_line(name, first_extra,
                   "the header declares " + std::to_string(layout.declared) +
                       " points but the data has " + std::to_string(layout.declared + extra) +
                       " (" + std::to_string(extra) + " more from this line on)");
  return Status::ok();
}

Status read_pcd_binary(std::string_view bytes, std::size_t start, const PcdLayout& layout,
                       const std::string& name, std::vector<Eigen::Vector3f>& points,
                       CloudFileInfo& info) {
  const std::size_t left = bytes.size() - start;
  const std::size_t point_bytes = layout.point_bytes;
  const std::uint64_t declared = static_cast<std::uint64_t>(layout.declared);
  if (point_bytes == 0 || declared > left / point_bytes)
    return at_offset(name, bytes.size(),
                     "binary data ends after " + n(point_bytes ? left / point_bytes : 0) + " of " +
                         n(declared) + " points (" + n(point_bytes) + " bytes each)");
  // Bytes past the declared points: the header undercounts, or files were joined.
  if (left > declared * point_bytes) {
    const std::size_t more = left % point_bytes;
    return at_offset(name, start + declared * point_bytes,
                     "the header declares " + n(declared) + " points (" + n(point_bytes) +
                         " bytes each) but the binary data holds " + n(left / point_bytes) +
                         (more ? " and " + bytes_n(more) + " more" : ""));
  }
  points.reserve(static_cast<std::size_t>(declared));
  for (std::uint64_t p = 0; p < declared; ++p) {
    const std::size_t base = start + p * point_bytes;
    double v[3];
    for (int k = 0; k < 3; ++k) {
      const PcdField& f = layout.fields[layout.xyz[k]];
      v[k] = read_float(bytes.data() + base + f.offset, f.size);
      if (beyond_float(v[k]))
        return at_offset(name, base + f.offset,
                         "point " + n(p) + ": " + beyond_float_message(f.name, v[k]));
    }
    keep(v, points, info);
  }
  return Status::ok();
}

// Decompresses LZF (liblzf's format, as PCL writes it) from `in` into exactly `out_size` bytes.
// A control byte c < 32 starts a literal run of c + 1 bytes; any other is a back-reference of
// (c >> 5) + 2 bytes (a length field of 7 adds the next byte) starting ((c & 31) << 8) + the next
// byte + 1 bytes back in the output, copied byte by byte (it may overlap what it writes).
// `offset` places in[0] in the file for errors.
Status lzf_decompress(std::string_view in, std::size_t offset, std::size_t out_size,
                      const std::string& name, std::vector<unsigned char>& out) {
  out.assign(out_size, 0);
  const auto* src = reinterpret_cast<const unsigned char*>(in.data());
  const auto too_long = [&](std::size_t at) {
    return at_offset(name, at,
                     "LZF data decompresses to more than the " + n(out_size) + " bytes declared");
  };
  std::size_t ip = 0, op = 0;
  while (ip < in.size()) {
    const std::size_t at = offset + ip;
    const unsigned ctrl = src[ip++];
    if (ctrl < 32) {
      const std::size_t run = ctrl + 1;
      if (run > in.size() - ip)
        return at_offset(name, at,
                         "LZF literal run of " + n(run) + " bytes is cut off by the end of the " +
                             "compressed data (" + n(in.size() - ip) + " bytes left)");
      if (run > out_size - op) return too_long(at);
      std::memcpy(out.data() + op, src + ip, run);
      ip += run;
      op += run;
      continue;
    }
    std::size_t length = ctrl >> 5;
    if ((length == 7 ? 2u : 1u) > in.size() - ip)
      return at_offset(name, at, "LZF back-reference is cut off by the end of the compressed data");
    if (length == 7) length += src[ip++];
    length += 2;
    const std::size_t back = ((ctrl & 31u) << 8) + src[ip++] + 1;
    if (back > op)
      return at_offset(name, at,
                       "LZF back-reference reaches " + n(back) + " bytes back, past the start of " +
                           "the output (" + n(op) + " bytes so far)");
    if (length > out_size - op) return too_long(at);
    for (std::size_t i = 0; i < length; ++i, ++op) out[op] = out[op - back];
  }
  if (op != out_size)
    return at_offset(
        name, offset + in.size(),
        "LZF data decompresses to " + n(op) + " bytes, not the " + n(out_size) + " declared");
  return Status::ok();
}

// binary_compressed: a uint32 compressed size, a uint32 uncompressed size, then LZF data whose
// uncompressed form is field-major (every point's field 0, then every point's field 1, ...).
Status read_pcd_compressed(std::string_view bytes, std::size_t start, const PcdLayout& layout,
                           const std::string& name, std::vector<Eigen::Vector3f>& points,
                           CloudFileInfo& info) {
  const std::size_t left = bytes.size() - start;
  if (left < 8)
    return at_offset(name, bytes.size(),
                     "binary_compressed data ends after " + n(left) +
                         " of the 8 bytes of its compressed and uncompressed sizes");
  std::uint32_t packed = 0, unpacked = 0;
  std::memcpy(&packed, bytes.data() + start, 4);
  std::memcpy(&unpacked, bytes.data() + start + 4, 4);
  const std::uint64_t point_bytes = layout.point_bytes;
  const std::uint64_t declared = static_cast<std::uint64_t>(layout.declared);
  std::uint64_t want = 0;
  const bool overflows = __builtin_mul_overflow(declared, point_bytes, &want);
  if (overflows || want != unpacked)
    return at_offset(name, start + 4,
                     "uncompressed size " + n(unpacked) + " is not the header's " + n(declared) +
                         " points of " + n(point_bytes) + " bytes" +
                         (overflows ? "" : " (" + n(want) + " bytes)"));
  if (unpacked > kMaxDecompressedBytes)
    return at_offset(name, start + 4,
                     "uncompressed size " + n(unpacked) + " is more than the reader's limit of " +
                         n(kMaxDecompressedBytes) + " bytes");
  if (packed > left - 8)
    return at_offset(
        name, bytes.size(),
        "compressed data ends after " + n(left - 8) + " of its " + n(packed) + " bytes");
  if (left - 8 > packed)
    return at_offset(name, start + 8 + packed,
                     "the " + bytes_n(packed) + " of compressed data are followed by " +
                         bytes_n(left - 8 - packed) + " more");
  if (unpacked > kMaxLzfRatio * packed)
    return at_offset(name, start + 4,
                     "uncompressed size " + n(unpacked) + " is more than LZF can expand " +
                         n(packed) + " compressed bytes to (" + n(kMaxLzfRatio) + " times)");
  std::vector<unsigned char> raw;
  PIVOT_RETURN_IF_ERROR(
      lzf_decompress(bytes.substr(start + 8, packed), start + 8, unpacked, name, raw));
  // Where each of x, y and z's blocks starts.
  std::size_t block[3] = {0, 0, 0}, at = 0;
  for (std::size_t i = 0; i < layout.fields.size(); ++i) {
    const PcdField& f = layout.fields[i];
    for (int k = 0; k < 3; ++k)
      if (layout.xyz[k] == static_cast<int>(i)) block[k] = at;
    at += static_cast<std::size_t>(f.size) * f.count * declared;
  }
  points.reserve(static_cast<std::size_t>(declared));
  for (std::uint64_t p = 0; p < declared; ++p) {
    double v[3];
    for (int k = 0; k < 3; ++k) {
      const PcdField& f = layout.fields[layout.xyz[k]];
      v[k] = read_float(reinterpret_cast<const char*>(raw.data()) + block[k] + p * f.size, f.size);
      if (beyond_float(v[k]))
        return Status::error(name + ": decompressed point " + n(p) + ": " +
                             beyond_float_message(f.name, v[k]));
    }
    keep(v, points, info);
  }
  return Status::ok();
}

}  // namespace

Status parse_pcd(std::string_view bytes, const std::string& name,
                 std::vector<Eigen::Vector3f>& points, CloudFileInfo& info) {
  points.clear();
  info = CloudFileInfo{};
  LineReader lines(bytes);
  PcdLayout layout;
  std::vector<PcdField>& fields = layout.fields;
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
      if (data != "ascii" && data != "binary" && data != "binary_compressed")
        return at_line(name, lines.line(),
                       "DATA " + q(data) + " is not ascii, binary or binary_compressed");
    } else {
      return at_line(name, lines.line(), "unknown header keyword " + q(key));
    }
  }
  // Layout and the x, y, z fields.
  std::int64_t offset = 0, column = 0;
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
    layout.xyz[k] = static_cast<int>(i);
  }
  if (layout.xyz[0] < 0 || layout.xyz[1] < 0 || layout.xyz[2] < 0)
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
  layout.declared = declared;
  layout.point_bytes = static_cast<std::size_t>(offset);
  layout.columns = static_cast<int>(column);
  const std::size_t start = lines.offset();
  if (data == "binary") return read_pcd_binary(bytes, start, layout, name, points, info);
  if (data == "binary_compressed")
    return read_pcd_compressed(bytes, start, layout, name, points, info);
  points.reserve(reservable(declared, bytes.size() - start, 2 * layout.columns));
  return read_pcd_ascii(lines, layout, name, points, info);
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
          for (int k = 0; k < 3; ++k) {
            if (xyz[k] != static_cast<int>(i)) continue;
            const std::string why = read_coordinate(t[col], v[k]);
            if (!why.empty())
              return at_line(name, lines.line(), why + " (vertex " + e.properties[i].name + ")");
          }
          ++col;
        }
        if (col != t.size())
          return at_line(name, lines.line(),
                         "vertex has " + std::to_string(t.size()) + " values, expected " +
                             std::to_string(col));
        keep(v, points, info);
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
        for (int k = 0; k < 3; ++k) {
          if (!is_vertex || xyz[k] != static_cast<int>(i)) continue;
          v[k] = read_float(bytes.data() + pos, static_cast<int>(size));
          if (beyond_float(v[k]))
            return at_offset(name, pos,
                             "vertex " + n(static_cast<std::uint64_t>(r)) + ": " +
                                 beyond_float_message(p.name, v[k]));
        }
        pos += size;
      }
      if (is_vertex) keep(v, points, info);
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
