// Transport options and the Fast DDS participant / QoS they map to.
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/topic/IContentFilter.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <system_error>
#include <vector>

#include "participant.hpp"
#include "preconditionPubSubTypes.h"

namespace pivot::dds {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastdds::rtps;

const char* transport_name(TransportKind kind) {
  switch (kind) {
    case TransportKind::kUdp:
      return "udp";
    case TransportKind::kShm:
      return "shm";
    case TransportKind::kLoopback:
      return "loopback";
  }
  return "?";
}

logs::Status parse_transport(std::string_view name, TransportKind* out) {
  for (TransportKind k : {TransportKind::kUdp, TransportKind::kShm, TransportKind::kLoopback}) {
    if (name == transport_name(k)) {
      *out = k;
      return logs::Status::ok();
    }
  }
  return logs::Status::error("unknown transport '" + std::string(name) +
                             "' (valid: udp, shm, loopback)");
}

logs::Status validate_transport(const TransportOptions& o) {
  if (o.domain < 0 || o.domain > 232)
    return logs::Status::error("domain " + std::to_string(o.domain) + " is outside 0..232");
  // Fast DDS refuses UDP buffers smaller than its largest datagram (65,500 bytes).
  if (o.socket_buffer_bytes < 65500)
    return logs::Status::error(
        "socket_buffer_bytes must be at least 65500 (the largest UDP "
        "datagram), not " +
        std::to_string(o.socket_buffer_bytes));
  if (o.shm_segment_bytes <= 0) return logs::Status::error("shm_segment_bytes must be > 0");
  if (!(o.announcement_period_s > 0) || !(o.lease_duration_s > o.announcement_period_s))
    return logs::Status::error(
        "announcement_period_s must be > 0 and lease_duration_s larger than it");
  return logs::Status::ok();
}

namespace {

// Every file under `dir` that some process maps, from the /proc/*/maps this process may read
// (not those of other users' or protected processes).
std::set<std::string> mapped_files(const std::string& dir) {
  namespace fs = std::filesystem;
  std::set<std::string> out;
  const std::string prefix = dir + "/";
  std::error_code ec;
  for (fs::directory_iterator it("/proc", ec), end; !ec && it != end; it.increment(ec)) {
    const std::string pid = it->path().filename().string();
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream maps(it->path() / "maps");
    if (!maps) continue;
    for (std::string line; std::getline(maps, line);) {
      const auto at = line.find(prefix);
      if (at == std::string::npos) continue;
      std::string path = line.substr(at);
      if (path.ends_with(" (deleted)")) continue;  // an unlinked file: not under the name any more
      out.insert(path);
    }
  }
  return out;
}

}  // namespace

logs::Status remove_stale_shm_files(const std::string& dir, int* removed) {
  namespace fs = std::filesystem;
  int count = 0;
  std::error_code ec;
  // Fast DDS's files by segment: "fastrtps_X" (the segment), "fastrtps_X_el" / "_sl" (its
  // exclusive or shared lock file) and "sem.fastrtps_X_mutex" (its named semaphore).
  std::map<std::string, std::vector<fs::path>> groups;
  std::set<std::string> locked_groups;  // groups with a lock file
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::string name = it->path().filename().string();
    std::string base;
    if (name.starts_with("sem.fastrtps_") && name.ends_with("_mutex")) {
      base = name.substr(4, name.size() - 4 - 6);
    } else if (name.starts_with("fastrtps_")) {
      base = name;
      if (name.ends_with("_el") || name.ends_with("_sl")) {
        base = name.substr(0, name.size() - 3);
        locked_groups.insert(base);
      }
    } else {
      continue;
    }
    groups[base].push_back(it->path());
  }
  if (ec) return logs::Status::error("reading " + dir + ": " + ec.message());
  const std::set<std::string> mapped = mapped_files(dir);
  const auto now = fs::file_time_type::clock::now();
  for (const auto& [base, files] : groups) {
    bool keep = false;
    for (const fs::path& f : files) {
      // Mapped by a living process, or so young that its creator may not hold the lock yet.
      const auto written = fs::last_write_time(f, ec);
      keep = keep || mapped.contains(f.string()) || ec || now - written < std::chrono::seconds(1);
    }
    if (keep) continue;
    int lock_fd = -1;
    if (locked_groups.contains(base)) {
      for (const fs::path& f : files)
        if (f.filename().string().size() == base.size() + 3 &&
            f.filename().string().starts_with(base))
          lock_fd = ::open(f.c_str(), O_RDONLY | O_CLOEXEC);
      // Held (shared or exclusive) by a living process: leave the group.
      if (lock_fd < 0 || flock(lock_fd, LOCK_EX | LOCK_NB) != 0) {
        if (lock_fd >= 0) ::close(lock_fd);
        continue;
      }
    }
    // Removed while the lock is held, so no process can take the names over halfway.
    for (const fs::path& f : files)
      if (fs::remove(f, ec)) ++count;
    if (lock_fd >= 0) ::close(lock_fd);
  }
  if (removed != nullptr) *removed = count;
  return logs::Status::ok();
}

const char* reply_status_name(ReplyStatus s) {
  switch (s) {
    case ReplyStatus::kOk:
      return "ok";
    case ReplyStatus::kMalformed:
      return "malformed";
    case ReplyStatus::kTooLarge:
      return "too large";
    case ReplyStatus::kDeadlineExceeded:
      return "deadline exceeded";
    case ReplyStatus::kWrongModel:
      return "wrong model";
    case ReplyStatus::kShuttingDown:
      return "shutting down";
    case ReplyStatus::kInternal:
      return "internal error";
  }
  return "unknown status";
}

namespace internal {

static eprosima::fastrtps::Duration_t duration(double s) {
  const double whole = std::floor(s);
  return {static_cast<int32_t>(whole), static_cast<uint32_t>((s - whole) * 1e9)};
}

std::string host_pid() {
  char host[256] = {};
  gethostname(host, sizeof(host) - 1);
  return std::string(host) + "-" + std::to_string(getpid());
}

fdds::DomainParticipantQos participant_qos(const TransportOptions& o, const std::string& name) {
  fdds::DomainParticipantQos qos;
  qos.name(name);
  auto& builtin = qos.wire_protocol().builtin;
  builtin.discovery_config.leaseDuration_announcementperiod = duration(o.announcement_period_s);
  builtin.discovery_config.leaseDuration = duration(o.lease_duration_s);
  qos.transport().use_builtin_transports = false;
  qos.transport().send_socket_buffer_size = static_cast<uint32_t>(o.socket_buffer_bytes);
  qos.transport().listen_socket_buffer_size = static_cast<uint32_t>(o.socket_buffer_bytes);
  if (o.kind == TransportKind::kShm) {
    auto shm = std::make_shared<rtps::SharedMemTransportDescriptor>();
    shm->segment_size(static_cast<uint32_t>(o.shm_segment_bytes));
    shm->max_message_size(static_cast<uint32_t>(o.shm_segment_bytes / 2));
    qos.transport().user_transports.push_back(shm);
    return qos;
  }
  auto udp = std::make_shared<rtps::UDPv4TransportDescriptor>();
  udp->sendBufferSize = static_cast<uint32_t>(o.socket_buffer_bytes);
  udp->receiveBufferSize = static_cast<uint32_t>(o.socket_buffer_bytes);
  if (o.kind == TransportKind::kLoopback) {
    // Loopback only: no multicast (lo often lacks it in containers); discovery by unicast to the
    // well-known ports of the first participants on 127.0.0.1.
    udp->interfaceWhiteList.push_back("127.0.0.1");
    eprosima::fastrtps::rtps::Locator_t peer;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
    builtin.initialPeersList.push_back(peer);
    // Each peer locator without a port expands to the ports of participant ids 0..range-1: room
    // for a server and a few dozen clients on one host.
    udp->maxInitialPeersRange = 40;
  }
  qos.transport().user_transports.push_back(udp);
  return qos;
}

namespace {
// Fast DDS delivers between participants of one process without the transport ("intraprocess")
// by default. Its 2.9 release crashed tearing that down: a test process holding two clients
// died of SIGSEGV in StatefulWriter::intraprocess_gap while deleting one of them (the other's
// discovery writer still listed the deleted reader). pivot's participants use the transport they
// were given, also within one process, unless the application chose an intraprocess setting
// itself (XML profile or XMLProfileManager::library_settings) before pivot's first participant.
void turn_intraprocess_delivery_off() {
  static std::once_flag once;
  std::call_once(once, [] {
    // The XML profiles (if any) are read first: they may set the library settings themselves.
    (void)fdds::DomainParticipantFactory::get_instance()->load_profiles();
    auto settings = eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings();
    if (settings.intraprocess_delivery != eprosima::fastrtps::INTRAPROCESS_FULL) return;
    settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
    eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(settings);
  });
}
}  // namespace

fdds::DomainParticipant* create_participant(const TransportOptions& o, const std::string& name) {
  turn_intraprocess_delivery_off();
  const auto qos = participant_qos(o, name);
  return fdds::DomainParticipantFactory::get_instance()->create_participant(
      static_cast<fdds::DomainId_t>(o.domain), qos);
}

void destroy_participant(fdds::DomainParticipant* p) {
  if (p == nullptr) return;
  (void)p->delete_contained_entities();
  (void)fdds::DomainParticipantFactory::get_instance()->delete_participant(p);
}

bool reply_may_be_for(const unsigned char* data, std::uint32_t length, std::string_view client_id) {
  constexpr std::uint32_t kHeader = 4, kIdAt = kHeader + 8, kCharsAt = kIdAt + 4;
  if (data == nullptr || length < kCharsAt) return true;  // not a reply: the reader decides
  const bool little_endian = (data[1] & 1) != 0;
  std::uint32_t n = 0;
  std::memcpy(&n, data + kIdAt, 4);
  if (little_endian != (std::endian::native == std::endian::little)) n = __builtin_bswap32(n);
  if (n == 0 || n > length - kCharsAt) return true;
  return n - 1 == client_id.size() && std::memcmp(data + kCharsAt, client_id.data(), n - 1) == 0;
}

namespace {

// The reply filter's class. A reader on the reply topic filtered with it gets the replies whose
// client_id equals the filter's one parameter (a quoted string, as in DDS-SQL). It reads the
// client id straight from the serialized sample, where ScoreReply's layout puts it: after the
// 4-byte encapsulation header, request_id (8 bytes at offset 0), then client_id as a 4-byte
// length (with the terminating NUL) and its characters at offset 8. That holds for plain CDR
// and XCDR2 alike, either byte order. The server registers the class too, but does not filter on
// its writer's side (server.cpp, kMaxWriterFilters: a Fast DDS 2.9 race). Fast DDS's
// DDS-SQL filter would select the same replies but deserialises every sample into dynamic data
// first: it made a 256-probability round trip 9-12 ms slower with 8 clients (2026-12-13).
constexpr const char* kClientIdFilterClass = "PIVOT_CLIENT_ID";

class ClientIdFilter final : public fdds::IContentFilter {
 public:
  explicit ClientIdFilter(std::string id) : id_(std::move(id)) {}
  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo& /*info*/,
                const GUID_t& /*reader*/) const override {
    return reply_may_be_for(payload.data, payload.length, id_);
  }

 private:
  std::string id_;
};

class ClientIdFilterFactory final : public fdds::IContentFilterFactory {
 public:
  ReturnCode_t create_content_filter(const char* /*class_name*/, const char* type_name,
                                     const fdds::TopicDataType* /*type*/,
                                     const char* /*expression*/, const ParameterSeq& parameters,
                                     fdds::IContentFilter*& filter) override {
    if (std::string_view(type_name) != "pivot_dds::ScoreReply" || parameters.length() != 1 ||
        parameters[0] == nullptr)
      return ReturnCode_t::RETCODE_BAD_PARAMETER;
    const std::string id = parameters[0];
    if (id.size() < 2 || id.front() != '\'' || id.back() != '\'')
      return ReturnCode_t::RETCODE_BAD_PARAMETER;
    delete static_cast<ClientIdFilter*>(filter);  // new parameters replace an old instance
    filter = new ClientIdFilter(id.substr(1, id.size() - 2));
    return ReturnCode_t::RETCODE_OK;
  }
  ReturnCode_t delete_content_filter(const char* /*class_name*/,
                                     fdds::IContentFilter* filter) override {
    delete static_cast<ClientIdFilter*>(filter);  // this factory makes no other kind
    return ReturnCode_t::RETCODE_OK;
  }
};

ClientIdFilterFactory& client_id_filter_factory() {
  static ClientIdFilterFactory factory;  // outlives every participant
  return factory;
}

}  // namespace

logs::Status create_topics(fdds::DomainParticipant* p, Topics* out) {
  if (p->register_content_filter_factory(kClientIdFilterClass, &client_id_filter_factory()) !=
      ReturnCode_t::RETCODE_OK)
    return logs::Status::error("could not register the reply filter's class");
  fdds::TypeSupport req_t(new pivot_dds::ScoreRequestPubSubType());
  fdds::TypeSupport rep_t(new pivot_dds::ScoreReplyPubSubType());
  fdds::TypeSupport health_t(new pivot_dds::HealthPubSubType());
  fdds::TypeSupport metrics_t(new pivot_dds::MetricsPubSubType());
  for (auto* t : {&req_t, &rep_t, &health_t, &metrics_t})
    if (t->register_type(p) != ReturnCode_t::RETCODE_OK)
      return logs::Status::error("could not register the DDS type " + t->get_type_name());
  out->request = p->create_topic(kRequestTopic, req_t.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  out->reply = p->create_topic(kReplyTopic, rep_t.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  out->health = p->create_topic(kHealthTopic, health_t.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  out->metrics = p->create_topic(kMetricsTopic, metrics_t.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  for (auto [topic, name] : {std::pair{out->request, kRequestTopic},
                             {out->reply, kReplyTopic},
                             {out->health, kHealthTopic},
                             {out->metrics, kMetricsTopic}})
    if (topic == nullptr)
      return logs::Status::error(std::string("could not create the DDS topic ") + name);
  return logs::Status::ok();
}

logs::Status check_client_id(const std::string& client_id) {
  if (client_id.find('\'') != std::string::npos)
    return logs::Status::error("client id '" + client_id +
                               "' holds a quote, which the reply filter's quoted parameter cannot");
  return logs::Status::ok();
}

logs::Status create_reply_filter(fdds::DomainParticipant* p, fdds::Topic* reply,
                                 const std::string& client_id, fdds::ContentFilteredTopic** out) {
  PIVOT_RETURN_IF_ERROR(check_client_id(client_id));
  *out = p->create_contentfilteredtopic(std::string(kReplyTopic) + "/own", reply, "client_id = %0",
                                        {"'" + client_id + "'"}, kClientIdFilterClass);
  if (*out == nullptr)
    return logs::Status::error("could not create the reply filter for client id '" + client_id +
                               "'");
  return logs::Status::ok();
}

static void common_stream(fdds::HistoryQosPolicy& h, fdds::ReliabilityQosPolicy& r,
                          fdds::DurabilityQosPolicy& d, int depth) {
  h.kind = fdds::KEEP_LAST_HISTORY_QOS;
  h.depth = depth;
  r.kind = fdds::RELIABLE_RELIABILITY_QOS;
  d.kind = fdds::VOLATILE_DURABILITY_QOS;
}

fdds::DataWriterQos stream_writer_qos(int depth) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  common_stream(q.history(), q.reliability(), q.durability(), depth);
  q.reliability().max_blocking_time = duration(0.1);
  q.endpoint().history_memory_policy =
      eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  q.data_sharing().off();
  q.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
  return q;
}

fdds::DataReaderQos stream_reader_qos(int depth) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  common_stream(q.history(), q.reliability(), q.durability(), depth);
  q.endpoint().history_memory_policy =
      eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  q.data_sharing().off();
  return q;
}

fdds::DataWriterQos latched_writer_qos() {
  fdds::DataWriterQos q = stream_writer_qos(1);
  q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  return q;
}

fdds::DataReaderQos latched_reader_qos() {
  fdds::DataReaderQos q = stream_reader_qos(1);
  q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  return q;
}

}  // namespace internal
}  // namespace pivot::dds
