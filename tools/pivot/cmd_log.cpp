// `pivot log info|validate|recover|cat|merge`: inspect, check, repair and merge MCAP logs.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/mcap_tools.hpp"
#include "pivot/logs/protobuf_json.hpp"

namespace pivot::tools {

namespace logs = pivot::logs;

namespace {

void check(const logs::Status& s, const std::string& what) {
  if (!s.is_ok()) throw CommandError(what + ": " + s.message());
}

// Log time in nanoseconds from seconds on the command line; past the last representable time
// means "after every message".
std::uint64_t nanoseconds(double s, const char* option) {
  if (!std::isfinite(s) || s < 0)
    throw CommandError(std::string(option) + " must be a finite, non-negative number of seconds");
  const double ns = s * 1e9;
  if (ns >= 18446744073709551615.0) return UINT64_MAX;
  return static_cast<std::uint64_t>(ns);
}

std::string seconds(std::uint64_t ns) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9f", static_cast<double>(ns) * 1e-9);
  return buf;
}

}  // namespace

void print_log_summary(const std::string& path) {
  logs::FileSummary s;
  check(logs::summarize_mcap(path, s), path);
  std::printf("file:        %s (%llu bytes)\n", path.c_str(),
              static_cast<unsigned long long>(s.file_size));
  std::printf("library:     %s   profile: %s   %s\n", s.header.library.c_str(),
              s.header.profile.empty() ? "(none)" : s.header.profile.c_str(),
              s.indexed ? "indexed" : "no summary (scanned)");
  std::printf("messages:    %llu\n", static_cast<unsigned long long>(s.message_count));
  if (s.message_count) {
    std::printf("time range:  %s s .. %s s (%s s)\n", seconds(s.message_start_time).c_str(),
                seconds(s.message_end_time).c_str(),
                seconds(s.message_end_time - s.message_start_time).c_str());
  }
  std::printf("channels:    %zu\n", s.channels.size());
  for (const auto& c : s.channels) {
    std::printf("  %4u  %-32s %8llu msgs  %s%s%s [%s]\n", c.channel.id, c.channel.topic.c_str(),
                static_cast<unsigned long long>(c.message_count),
                c.schema_name.empty() ? "(no schema)" : c.schema_name.c_str(),
                c.schema_encoding.empty() ? "" : " / ", c.schema_encoding.c_str(),
                c.channel.message_encoding.c_str());
  }
  for (const auto& [name, c] : s.compression) {
    const double ratio = c.compressed_bytes ? static_cast<double>(c.uncompressed_bytes) /
                                                  static_cast<double>(c.compressed_bytes)
                                            : 1.0;
    std::printf("chunks:      %llu %s, %llu -> %llu bytes (ratio %.2f)\n",
                static_cast<unsigned long long>(c.chunks),
                name.empty() ? "uncompressed" : name.c_str(),
                static_cast<unsigned long long>(c.uncompressed_bytes),
                static_cast<unsigned long long>(c.compressed_bytes), ratio);
  }
  std::printf("attachments: %llu   metadata: %llu\n",
              static_cast<unsigned long long>(s.attachment_count),
              static_cast<unsigned long long>(s.metadata_count));
}

namespace {

// One line per message: log time, topic, then the decoded content.
void cat(const std::string& path, const std::vector<std::string>& topics, double start_s,
         double end_s) {
  logs::McapReader reader;
  check(reader.open(path), path);
  logs::ReadMessagesOptions options;
  options.topics = topics;
  options.start_time = nanoseconds(start_s, "--start");
  if (end_s != -1.0) options.end_time = nanoseconds(end_s, "--end");
  logs::ProtobufDecoder decoder;
  std::string json;
  logs::Status failure;
  check(reader.read_messages(options,
                             [&](const logs::MessageEvent& e) {
                               if (e.schema && e.schema->encoding == "protobuf") {
                                 failure = decoder.to_json(*e.schema, e.message.data, json);
                                 if (!failure.is_ok()) return false;
                               } else if (e.channel.message_encoding == "json") {
                                 json.assign(e.message.data.begin(), e.message.data.end());
                               } else {
                                 json = "{\"bytes\":" + std::to_string(e.message.data.size()) + "}";
                               }
                               std::printf("%s %s %s\n", seconds(e.message.log_time).c_str(),
                                           e.channel.topic.c_str(), json.c_str());
                               return true;
                             }),
        path);
  check(failure, path);
}

}  // namespace

void add_log_commands(CLI::App& app) {
  CLI::App* log = app.add_subcommand("log", "Inspect, check and repair MCAP logs");
  log->require_subcommand(1);

  auto path = std::make_shared<std::string>();
  CLI::App* info = log->add_subcommand(
      "info", "Channels, schemas, message counts, time range, chunk compression");
  info->add_option("file", *path, "MCAP file")->required();
  info->callback([path] { print_log_summary(*path); });

  auto vpath = std::make_shared<std::string>();
  CLI::App* validate = log->add_subcommand(
      "validate", "Check structure, CRCs and index consistency; exit 1 with the reason");
  validate->add_option("file", *vpath, "MCAP file")->required();
  validate->callback([vpath] {
    check(logs::validate_mcap(*vpath), *vpath);
    std::printf("%s: valid\n", vpath->c_str());
  });

  auto in = std::make_shared<std::string>(), out = std::make_shared<std::string>();
  CLI::App* recover = log->add_subcommand(
      "recover", "Copy every intact record of a truncated or damaged log into a complete one");
  recover->add_option("in", *in, "damaged MCAP file")->required();
  recover->add_option("out", *out, "recovered MCAP file to write")->required();
  recover->callback([in, out] {
    if (*in == *out)
      throw CommandError("recover: IN and OUT must differ (the input is never overwritten)");
    logs::RecoveryReport r;
    check(logs::recover_mcap(*in, *out, r), "recover " + *in);
    std::printf(
        "recovered %llu messages from %llu complete chunks, %llu schemas, %llu channels, %llu "
        "attachments, %llu metadata into %s\n",
        static_cast<unsigned long long>(r.messages), static_cast<unsigned long long>(r.chunks),
        static_cast<unsigned long long>(r.schemas), static_cast<unsigned long long>(r.channels),
        static_cast<unsigned long long>(r.attachments), static_cast<unsigned long long>(r.metadata),
        out->c_str());
    if (!r.stopped_because.empty()) {
      std::printf("input intact up to byte %llu; stopped there: %s\n",
                  static_cast<unsigned long long>(r.good_bytes), r.stopped_because.c_str());
    }
  });

  auto cpath = std::make_shared<std::string>();
  auto topics = std::make_shared<std::vector<std::string>>();
  auto start = std::make_shared<double>(0.0), end = std::make_shared<double>(-1.0);
  CLI::App* catc =
      log->add_subcommand("cat", "Print decoded messages, one line each: time, topic, JSON");
  catc->add_option("file", *cpath, "MCAP file")->required();
  catc->add_option("--topic,-t", *topics, "only these topics (repeatable)");
  catc->add_option("--start", *start, "from this log time, seconds (inclusive)");
  catc->add_option("--end", *end, "up to this log time, seconds (exclusive)");
  catc->callback([cpath, topics, start, end] { cat(*cpath, *topics, *start, *end); });

  auto mout = std::make_shared<std::string>();
  auto minputs = std::make_shared<std::vector<std::string>>();
  CLI::App* merge = log->add_subcommand(
      "merge",
      "Merge logs into one indexed log: schemas and channels deduplicated, messages input by "
      "input, each in log-time order");
  merge->add_option("out", *mout, "merged MCAP file to write")->required();
  merge
      ->add_option("inputs", *minputs,
                   "logs to merge, in this order (a folder: its .mcap files in name order)")
      ->required();
  merge->callback([mout, minputs] {
    std::vector<std::string> files;
    // Both messages name what was wrong (a path, or "merge: ...").
    if (const logs::Status s = logs::expand_mcap_paths(*minputs, files); !s.is_ok())
      throw CommandError("merge: " + s.message());
    logs::MergeReport r;
    if (const logs::Status s = logs::merge_mcap(files, *mout, r); !s.is_ok())
      throw CommandError(s.message());
    std::printf(
        "merged %llu messages of %llu logs (%llu schemas, %llu channels, %llu attachments, "
        "%llu metadata) into %s\n",
        static_cast<unsigned long long>(r.messages), static_cast<unsigned long long>(r.inputs),
        static_cast<unsigned long long>(r.schemas), static_cast<unsigned long long>(r.channels),
        static_cast<unsigned long long>(r.attachments), static_cast<unsigned long long>(r.metadata),
        mout->c_str());
  });
}

}  // namespace pivot::tools
