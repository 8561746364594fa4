// diff_logs (log_diff.hpp): pairs the messages of each topic by index and compares them, bytes
// first, then field by field through the schemas' descriptors.
#include "pivot/logs/log_diff.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/protobuf_json.hpp"

namespace pivot::logs {

namespace pb = google::protobuf;

namespace {

std::string seconds_text(std::uint64_t ns) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9f s", static_cast<double>(ns) * 1e-9);
  return buf;
}

std::string number_text(double v, bool is_float) {
  char buf[40];
  std::snprintf(buf, sizeof buf, is_float ? "%.9g" : "%.17g", v);
  return buf;
}

// A string value for a report: quoted, cut after 60 bytes.
std::string string_text(const std::string& s) {
  return '"' + (s.size() > 60 ? s.substr(0, 60) + "...\"" : s + '"');
}

// Bytes values for a report: their sizes and, when they have one, the first byte that differs.
void bytes_texts(const std::string& a, const std::string& b, std::string& ta, std::string& tb) {
  ta = std::to_string(a.size()) + " bytes";
  tb = std::to_string(b.size()) + " bytes";
  const std::size_t n = std::min(a.size(), b.size());
  std::size_t k = 0;
  while (k < n && a[k] == b[k]) ++k;
  if (k == n) return;
  char buf[48];
  std::snprintf(buf, sizeof buf, ", byte %zu = 0x%02x", k, static_cast<unsigned char>(a[k]));
  ta += buf;
  std::snprintf(buf, sizeof buf, ", byte %zu = 0x%02x", k, static_cast<unsigned char>(b[k]));
  tb += buf;
}

struct FieldDifference {
  std::string path, a, b;
};

// Compares two decoded messages whose descriptors may come from different schemas (fields are
// matched by number). Not copyable; holds references.
class Comparer {
 public:
  Comparer(const std::optional<Tolerance>& tolerance, const std::set<std::string>* ignore)
      : tolerance_(tolerance), ignore_(ignore) {}
  Comparer(const Comparer&) = delete;
  Comparer& operator=(const Comparer&) = delete;

  // True when equal; otherwise `d` names the first field that differs (in field-number order).
  bool messages(const pb::Message& a, const pb::Message& b, const std::string& prefix,
                FieldDifference& d) const {
    const pb::Descriptor& da = *a.GetDescriptor();
    const pb::Descriptor& db = *b.GetDescriptor();
    std::vector<int> numbers;
    for (int i = 0; i < da.field_count(); ++i) numbers.push_back(da.field(i)->number());
    for (int i = 0; i < db.field_count(); ++i) numbers.push_back(db.field(i)->number());
    std::sort(numbers.begin(), numbers.end());
    numbers.erase(std::unique(numbers.begin(), numbers.end()), numbers.end());
    for (int number : numbers) {
      const pb::FieldDescriptor* fa = da.FindFieldByNumber(number);
      const pb::FieldDescriptor* fb = db.FindFieldByNumber(number);
      const std::string path = prefix + (fa ? fa->name() : fb->name());
      if (ignored(path)) continue;
      if (!fa || !fb) {
        // A field one schema lacks differs only when the other message sets it.
        const bool set = fa ? is_set(a, *fa) : is_set(b, *fb);
        if (!set) continue;
        d = {path, fa ? "(set)" : "(not in this schema)", fb ? "(set)" : "(not in this schema)"};
        return false;
      }
      if (fa->cpp_type() != fb->cpp_type() || fa->is_repeated() != fb->is_repeated()) {
        d = {path, fa->type_name(), fb->type_name()};
        return false;
      }
      if (!field(a, *fa, b, *fb, path, d)) return false;
    }
    return true;
  }

 private:
  [[nodiscard]] bool ignored(const std::string& path) const {
    return ignore_ && ignore_->count(path) != 0;
  }

  static bool is_set(const pb::Message& m, const pb::FieldDescriptor& f) {
    const pb::Reflection& r = *m.GetReflection();
    return f.is_repeated() ? r.FieldSize(m, &f) > 0 : r.HasField(m, &f);
  }

  bool field(const pb::Message& a, const pb::FieldDescriptor& fa, const pb::Message& b,
             const pb::FieldDescriptor& fb, const std::string& path, FieldDifference& d) const {
    if (!fa.is_repeated()) return value(a, fa, -1, b, fb, -1, path, d);
    const int na = a.GetReflection()->FieldSize(a, &fa);
    const int nb = b.GetReflection()->FieldSize(b, &fb);
    if (na != nb) {
      d = {path, std::to_string(na) + " elements", std::to_string(nb) + " elements"};
      return false;
    }
    for (int i = 0; i < na; ++i) {
      const std::string element = path + "[" + std::to_string(i) + "]";
      if (ignored(element)) continue;
      if (!value(a, fa, i, b, fb, i, element, d)) return false;
    }
    return true;
  }

  // Numbers: bit for bit without a tolerance, else within it.
  [[nodiscard]] bool close(double a, double b) const {
    if (!tolerance_) return std::memcmp(&a, &b, sizeof a) == 0;
    if (a == b || (std::isnan(a) && std::isnan(b))) return true;
    return std::fabs(a - b) <=
           tolerance_->abs + tolerance_->rel * std::max(std::fabs(a), std::fabs(b));
  }

  template <typename T>
  bool integers(T a, T b, const std::string& path, FieldDifference& d) const {
    if (a == b || (tolerance_ && close(static_cast<double>(a), static_cast<double>(b))))
      return true;
    d = {path, std::to_string(a), std::to_string(b)};
    return false;
  }

  // One value of each: element `ia`/`ib` of a repeated field, or the singular value (index < 0).
  bool value(const pb::Message& a, const pb::FieldDescriptor& fa, int ia, const pb::Message& b,
             const pb::FieldDescriptor& fb, int ib, const std::string& path,
             FieldDifference& d) const {
    const pb::Reflection& ra = *a.GetReflection();
    const pb::Reflection& rb = *b.GetReflection();
    const bool rep = ia >= 0;
    using T = pb::FieldDescriptor;
    switch (fa.cpp_type()) {
      case T::CPPTYPE_INT32:
        return integers(rep ? ra.GetRepeatedInt32(a, &fa, ia) : ra.GetInt32(a, &fa),
                        rep ? rb.GetRepeatedInt32(b, &fb, ib) : rb.GetInt32(b, &fb), path, d);
      case T::CPPTYPE_UINT32:
        return integers(rep ? ra.GetRepeatedUInt32(a, &fa, ia) : ra.GetUInt32(a, &fa),
                        rep ? rb.GetRepeatedUInt32(b, &fb, ib) : rb.GetUInt32(b, &fb), path, d);
      case T::CPPTYPE_INT64:
        return integers(rep ? ra.GetRepeatedInt64(a, &fa, ia) : ra.GetInt64(a, &fa),
                        rep ? rb.GetRepeatedInt64(b, &fb, ib) : rb.GetInt64(b, &fb), path, d);
      case T::CPPTYPE_UINT64:
        return integers(rep ? ra.GetRepeatedUInt64(a, &fa, ia) : ra.GetUInt64(a, &fa),
                        rep ? rb.GetRepeatedUInt64(b, &fb, ib) : rb.GetUInt64(b, &fb), path, d);
      case T::CPPTYPE_DOUBLE:
      case T::CPPTYPE_FLOAT: {
        const bool is_float = fa.cpp_type() == T::CPPTYPE_FLOAT;
        const double va = is_float
                              ? (rep ? ra.GetRepeatedFloat(a, &fa, ia) : ra.GetFloat(a, &fa))
                              : (rep ? ra.GetRepeatedDouble(a, &fa, ia) : ra.GetDouble(a, &fa));
        const double vb = is_float
                              ? (rep ? rb.GetRepeatedFloat(b, &fb, ib) : rb.GetFloat(b, &fb))
                              : (rep ? rb.GetRepeatedDouble(b, &fb, ib) : rb.GetDouble(b, &fb));
        if (close(va, vb)) return true;
        d = {path, number_text(va, is_float), number_text(vb, is_float)};
        return false;
      }
      case T::CPPTYPE_BOOL: {
        const bool va = rep ? ra.GetRepeatedBool(a, &fa, ia) : ra.GetBool(a, &fa);
        const bool vb = rep ? rb.GetRepeatedBool(b, &fb, ib) : rb.GetBool(b, &fb);
        if (va == vb) return true;
        d = {path, va ? "true" : "false", vb ? "true" : "false"};
        return false;
      }
      case T::CPPTYPE_ENUM: {
        const int va = rep ? ra.GetRepeatedEnumValue(a, &fa, ia) : ra.GetEnumValue(a, &fa);
        const int vb = rep ? rb.GetRepeatedEnumValue(b, &fb, ib) : rb.GetEnumValue(b, &fb);
        if (va == vb) return true;
        d = {path, std::to_string(va), std::to_string(vb)};
        return false;
      }
      case T::CPPTYPE_STRING: {
        const std::string va = rep ? ra.GetRepeatedString(a, &fa, ia) : ra.GetString(a, &fa);
        const std::string vb = rep ? rb.GetRepeatedString(b, &fb, ib) : rb.GetString(b, &fb);
        if (va == vb) return true;
        if (fa.type() == T::TYPE_BYTES)
          bytes_texts(va, vb, d.a, d.b);
        else
          d.a = string_text(va), d.b = string_text(vb);
        d.path = path;
        return false;
      }
      case T::CPPTYPE_MESSAGE:
        return messages(rep ? ra.GetRepeatedMessage(a, &fa, ia) : ra.GetMessage(a, &fa),
                        rep ? rb.GetRepeatedMessage(b, &fb, ib) : rb.GetMessage(b, &fb), path + ".",
                        d);
    }
    return true;
  }

  const std::optional<Tolerance>& tolerance_;
  const std::set<std::string>* ignore_;
};

// One message of the first log, kept while the second log's messages on its topic stream past.
struct Stored {
  std::uint64_t log_time = 0;
  const Schema* schema = nullptr;
  std::string encoding;
  Bytes data;
};

// The two logs' readers and decoders (one decoder per log: schema ids are per file).
struct Logs {
  McapReader a, b;
  ProtobufDecoder decode_a, decode_b;
};

// Compares one pair; `d` names the difference when `same` turns false.
Status compare(Logs& logs, const Stored& x, const MessageEvent& y, const DiffOptions& options,
               const std::set<std::string>* ignore, bool& same, FieldDifference& d) {
  same = false;
  if (x.log_time != y.message.log_time) {
    d = {"(log time)", seconds_text(x.log_time), seconds_text(y.message.log_time)};
    return Status::ok();
  }
  const std::string name_x = x.schema ? x.schema->name : "",
                    name_y = y.schema ? y.schema->name : "";
  if (name_x != name_y || x.encoding != y.channel.message_encoding) {
    d = {"(schema)", name_x + " [" + x.encoding + "]",
         name_y + " [" + y.channel.message_encoding + "]"};
    return Status::ok();
  }
  if (std::equal(x.data.begin(), x.data.end(), y.message.data.begin(), y.message.data.end())) {
    same = true;
    return Status::ok();
  }
  if (!x.schema || x.schema->encoding != "protobuf" || x.encoding != "protobuf") {
    d.path = "(bytes)";
    bytes_texts(std::string(x.data.begin(), x.data.end()),
                std::string(y.message.data.begin(), y.message.data.end()), d.a, d.b);
    return Status::ok();
  }
  std::unique_ptr<pb::Message> mx, my;
  PIVOT_RETURN_IF_ERROR(logs.decode_a.parse(*x.schema, x.data, mx));
  PIVOT_RETURN_IF_ERROR(logs.decode_b.parse(*y.schema, y.message.data, my));
  same = Comparer(options.tolerance, ignore).messages(*mx, *my, "", d);
  return Status::ok();
}

Status diff_topic(Logs& logs, const std::string& topic, const DiffOptions& options,
                  TopicDiff& counts, std::optional<Divergence>& first) {
  ReadMessagesOptions only;
  only.topics = {topic};
  std::vector<Stored> stored;
  PIVOT_RETURN_IF_ERROR(logs.a.read_messages(only, [&](const MessageEvent& e) {
    stored.push_back({e.message.log_time, e.schema, e.channel.message_encoding,
                      Bytes(e.message.data.begin(), e.message.data.end())});
    return true;
  }));
  const auto it = options.ignore.find(topic);
  const std::set<std::string>* ignore = it == options.ignore.end() ? nullptr : &it->second;
  std::size_t k = 0;
  Status failure;
  PIVOT_RETURN_IF_ERROR(logs.b.read_messages(only, [&](const MessageEvent& e) {
    if (k >= stored.size()) {
      ++counts.extra;
      if (!first)
        first = Divergence{topic, k, e.message.log_time, "(extra)", "(none)", "a message"};
    } else {
      bool same = false;
      FieldDifference d;
      failure = compare(logs, stored[k], e, options, ignore, same, d);
      if (!failure.is_ok()) return false;
      ++(same ? counts.equal : counts.differing);
      if (!same && !first) first = Divergence{topic, k, stored[k].log_time, d.path, d.a, d.b};
    }
    ++k;
    return true;
  }));
  PIVOT_RETURN_IF_ERROR(failure.with_context(topic));
  for (; k < stored.size(); ++k) {
    ++counts.missing;
    if (!first)
      first = Divergence{topic, k, stored[k].log_time, "(missing)", "a message", "(none)"};
  }
  return Status::ok();
}

}  // namespace

Status diff_logs(const std::string& a, const std::string& b, const DiffOptions& options,
                 DiffReport& report) {
  report = {};
  Logs logs;
  PIVOT_RETURN_IF_ERROR(logs.a.open(a).with_context(a));
  PIVOT_RETURN_IF_ERROR(logs.b.open(b).with_context(b));
  std::set<std::string> topics;
  for (const auto& [id, c] : logs.a.channels()) topics.insert(c.topic);
  for (const auto& [id, c] : logs.b.channels()) topics.insert(c.topic);
  for (const std::string& topic : topics) {
    std::optional<Divergence> first;
    PIVOT_RETURN_IF_ERROR(diff_topic(logs, topic, options, report.topics[topic], first));
    if (first && (!report.first || first->log_time < report.first->log_time)) report.first = first;
  }
  return Status::ok();
}

}  // namespace pivot::logs
