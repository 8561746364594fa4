// Transport options and the Fast DDS participant / QoS they map to.
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <unistd.h>

#include <cmath>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include "participant.hpp"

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
  if (o.socket_buffer_bytes <= 0) return logs::Status::error("socket_buffer_bytes must be > 0");
  if (o.shm_segment_bytes <= 0) return logs::Status::error("shm_segment_bytes must be > 0");
  if (!(o.announcement_period_s > 0) || !(o.lease_duration_s > o.announcement_period_s))
    return logs::Status::error(
        "announcement_period_s must be > 0 and lease_duration_s larger than it");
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

fdds::DomainParticipant* create_participant(const TransportOptions& o, const std::string& name) {
  const auto qos = participant_qos(o, name);
  return fdds::DomainParticipantFactory::get_instance()->create_participant(
      static_cast<fdds::DomainId_t>(o.domain), qos);
}

void destroy_participant(fdds::DomainParticipant* p) {
  if (p == nullptr) return;
  (void)p->delete_contained_entities();
  (void)fdds::DomainParticipantFactory::get_instance()->delete_participant(p);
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
