// How the precondition server and its clients reach each other over DDS (docs/serve.md): the DDS
// domain and which transport carries the samples. Plain data; no Fast DDS types here.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "pivot/logs/status.hpp"

namespace pivot::dds {

/// kUdp: UDPv4 on every interface (multicast discovery, the Fast DDS default without shared
/// memory). kShm: shared memory only (one host; segments in /dev/shm sized for the largest
/// sample). kLoopback: UDPv4 on 127.0.0.1 only, unicast discovery; what every test uses.
enum class TransportKind { kUdp, kShm, kLoopback };

/// "udp", "shm", "loopback"; parse_transport rejects anything else naming the valid values.
[[nodiscard]] const char* transport_name(TransportKind kind);
[[nodiscard]] logs::Status parse_transport(std::string_view name, TransportKind* out);

/// Copyable plain data.
struct TransportOptions {
  int domain = 0;  ///< DDS domain id, 0..232 (tests use 0..101, one each).
  TransportKind kind = TransportKind::kUdp;
  /// Socket send/receive buffers in bytes, >= 65500 (the largest UDP datagram); the Linux default
  /// 208 KB drops samples above ~300 KB.
  int socket_buffer_bytes = 8 << 20;
  /// Shared-memory segment size in bytes (kShm); must exceed the largest sample.
  int shm_segment_bytes = 16 << 20;
  /// Participant announcement period, seconds; 0.25 s lets a new peer match within ~0.3 s.
  double announcement_period_s = 0.25;
  /// A peer silent this long is dropped (a killed server unmatches after it), seconds.
  double lease_duration_s = 2.0;
  /// How this side's reader takes requests (server) or replies (client). false (the default):
  /// best effort, DDS's own default for readers, and pivot recovers a lost sample itself: a
  /// client sends an unanswered request again after ClientOptions::resend_after_s (whatever its
  /// own reader), and a server drops a copy of a request it holds or answers it again from its
  /// last replies. true: DDS reliable, the middleware acknowledging and retransmitting every
  /// sample; that costs acknowledgement traffic and timer wake-ups on every sample, 0.07-0.2 ms
  /// per round trip on a 2-vCPU VM (docs/benchmarks.md), and repairs a loss within a heartbeat
  /// period rather than resend_after_s, which matters over a lossy network. Writers are always
  /// reliable, so either kind of reader matches them and the two sides may choose differently
  /// (docs/serve.md, Delivery).
  bool reliable = false;
};

/// Checks domain range and positive sizes; errors name the field.
[[nodiscard]] logs::Status validate_transport(const TransportOptions& options);

/// Removes the shared-memory files (segments, port queues, their lock files and semaphores) that
/// Fast DDS processes killed without shutting down left in `dir`. A segment's files are removed
/// only when no process maps any of them, none is younger than 1 s, and its lock file, where it
/// has one, is not held: Fast DDS holds the lock of each `<name>_el` / `<name>_sl` file as long as
/// its owner lives. Which processes map a file is read from /proc/*/maps; processes whose maps
/// cannot be read (other users', protected ones) are taken not to use it, so run this as the user
/// of the DDS processes. Fast DDS itself reclaims a dead owner's locked segments when a new
/// shared-memory participant starts, but not the port queues of a live peer that a killed
/// process was writing to; this removes both. `removed` (optional) counts the files removed.
/// Errors name an unreadable directory.
[[nodiscard]] logs::Status remove_stale_shm_files(const std::string& dir = "/dev/shm",
                                                  int* removed = nullptr);

/// Topic names shared by the server and clients.
inline constexpr const char* kRequestTopic = "pivot/precondition/request";
inline constexpr const char* kReplyTopic = "pivot/precondition/reply";
inline constexpr const char* kHealthTopic = "pivot/precondition/health";
inline constexpr const char* kMetricsTopic = "pivot/precondition/metrics";

/// Reply status codes (ScoreReply.status on the wire).
enum class ReplyStatus : int {
  kOk = 0,
  kMalformed = 1,         ///< wrong counts, wrong param_dim, non-finite values
  kTooLarge = 2,          ///< more parameter vectors than the server accepts per request
  kDeadlineExceeded = 3,  ///< the deadline passed before the request was computed
  kWrongModel = 4,        ///< asked for a model name / version the server does not serve
  kShuttingDown = 5,      ///< arrived after shutdown began
  kInternal = 6,          ///< the engine failed
};
[[nodiscard]] const char* reply_status_name(ReplyStatus status);

/// One metrics snapshot (also the metrics topic's content). Times in milliseconds over the last
/// few thousand requests; rates over the last period. Copyable.
struct ServerMetrics {
  std::uint64_t requests = 0;    ///< replies sent, ok or not
  std::uint64_t errors = 0;      ///< error replies among them
  std::uint64_t parameters = 0;  ///< parameter vectors scored
  std::uint64_t batches = 0;
  double mean_batch_requests = 0, mean_batch_parameters = 0;
  double queue_p50_ms = 0, queue_p99_ms = 0, compute_p50_ms = 0, compute_p99_ms = 0;
  double requests_per_s = 0, parameters_per_s = 0;
  /// Copies of a request (a client sending an unanswered request again,
  /// ClientOptions::resend_after_s) that were not computed: dropped while the server held the
  /// request (queued or computing), or answered again from its last 1,024 replies.
  std::uint64_t duplicates = 0;
};

/// The health topic's content: what the server serves and whether it takes requests (false once
/// shutdown began). Copyable.
struct ServerHealth {
  std::string server_id, model_name, model_version;
  bool ready = false;
  int max_batch = 0, workers = 0;
  double uptime_s = 0;
};

}  // namespace pivot::dds
