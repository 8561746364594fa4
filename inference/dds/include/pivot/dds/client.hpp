// The precondition server's client (docs/serve.md): one DDS participant, a request writer and a
// reply reader that keeps only replies carrying this client's id. Calls are matched to replies by
// request id; a reply for a request no longer pending (answered, timed out) is counted and dropped.
// When a server (re)appears, every pending request is sent again, so a restarted server resumes.
#pragma once

#include <cstdint>
#include <future>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pivot/dds/transport.hpp"
#include "pivot/logs/status.hpp"

namespace pivot::dds {

/// Copyable plain data.
struct ClientOptions {
  TransportOptions transport;
  std::string client_id;  ///< "" = "<hostname>-<pid>-<n>", unique per Client in the process
  /// How long a blocking score() polls for its reply before it sleeps, microseconds, 0..1e6;
  /// 0 = it sleeps at once. A core that went idle is slow to wake (on a virtual machine, 0.1-0.3
  /// ms after a few milliseconds idle) and a sleeping caller pays that on top of the round trip;
  /// a polling caller keeps its core awake, at the price of that core while it waits. Worth it for
  /// one latency-critical caller with a core to spare, not for many callers sharing few cores.
  /// Async calls never poll.
  double poll_us = 0.0;
  /// A request still unanswered after this many seconds is sent again, and again after twice
  /// that, four times that, … (at most max_resend_interval_s apart) until its timeout; the
  /// server drops a copy of a request it still
  /// holds, and a reply to a copy arriving after the first is counted in stray_replies(). This is
  /// how a request lost by a best-effort server reader (TransportOptions::reliable) is recovered,
  /// and, with any reader, one written before the server's reader had matched this client's
  /// writer (the client may see the match first). Finite, > 0.
  double resend_after_s = 0.1;
  /// The longest wait between two sends of an unanswered request, seconds (finite, > 0; a value
  /// below resend_after_s means resend_after_s): a request whose copies were lost for a while (a
  /// server stopped, a link down) reaches the server at most this long after it can hear again.
  double max_resend_interval_s = 1.0;
  /// The id of this client's first request; the next ones count up from it. 0 = drawn at random
  /// for each Client (below 2^62), so that a client restarted with the same client_id is not
  /// answered with replies meant for the one before it (the server's transient-local reply
  /// history offers a new reader the last replies with its client id, and the server answers a
  /// copy of a request it answered lately from its last replies). Set it only where ids must be
  /// the same from run to run and client ids are never reused.
  std::uint64_t first_request_id = 0;
};

/// One request: spans must stay valid until score/score_async returns (they are copied into the
/// sample). Points are n × 3 floats, metres, scene frame; params N × param_dim floats.
struct ScoreRequestView {
  std::span<const float> object_xyz;
  std::span<const float> env_xyz;
  std::span<const float> params;
  int param_dim = 12;
  std::string model_name;     ///< "" = any
  std::string model_version;  ///< "" = any
  /// Absolute deadline, CLOCK_REALTIME nanoseconds since the epoch; 0 = none.
  std::int64_t deadline_unix_ns = 0;
};

/// A reply. status != kOk carries the server's message. Copyable.
struct ScoreReply {
  std::uint64_t request_id = 0;
  ReplyStatus status = ReplyStatus::kOk;
  std::string message;
  std::vector<float> probabilities;  ///< N
  std::vector<float> dynamics;       ///< N × 3 (dx, dy metres, dyaw radians) or empty
  std::string model_version;
  double queue_ms = 0, compute_ms = 0;
  /// From writing the request (its last sending, where it was sent again) to the reply's arrival
  /// in this client (the caller's own wake-up not included); 0 for a reply that is not the
  /// server's.
  double round_trip_ms = 0;
};

/// What an async call resolves to: a transport-level Status (timeout, not matched, write failure)
/// and, when that is ok, the server's reply (which may itself be an error status). Copyable.
struct ScoreOutcome {
  logs::Status status;
  ScoreReply reply;
};

/// Move-only owner of the participant and its threads.
class Client {
 public:
  [[nodiscard]] static logs::Status create(const ClientOptions& options,
                                           std::unique_ptr<Client>* out);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  /// Blocks until a server's request reader and reply writer are both matched, or errors with
  /// "no precondition server matched on domain D within T s".
  [[nodiscard]] logs::Status wait_for_server(double timeout_s);
  /// Sends the request and blocks for its reply, at most timeout_s (error "timed out after T s
  /// waiting for the reply to request N"). A transport error leaves *out untouched.
  [[nodiscard]] logs::Status score(const ScoreRequestView& request, double timeout_s,
                                   ScoreReply* out);
  /// Sends the request; the future resolves with the reply or a timeout after timeout_s.
  [[nodiscard]] std::future<ScoreOutcome> score_async(const ScoreRequestView& request,
                                                      double timeout_s);

  /// The latest health / metrics sample of a server (false when none came yet). Health is
  /// latched (a late client gets the last one); metrics arrive once per server period.
  [[nodiscard]] bool server_health(ServerHealth* out) const;
  [[nodiscard]] bool server_metrics(ServerMetrics* out) const;

  [[nodiscard]] const std::string& client_id() const;
  /// Replies whose request was no longer pending (duplicates after a resend, or late ones).
  [[nodiscard]] std::uint64_t stray_replies() const;
  /// Requests sent again: because a server (re)matched while they were pending, or because they
  /// were unanswered after resend_after_s (and each doubling after it).
  [[nodiscard]] std::uint64_t resent_requests() const;
  /// Replies to other clients that reached this one. The reply reader filters on the client id
  /// (Fast DDS applies it as replies arrive), so this stays 0 unless a server or another
  /// DDS implementation ignores the filter; such replies are dropped.
  [[nodiscard]] std::uint64_t foreign_replies() const;

  struct Impl;

 private:
  Client();
  std::unique_ptr<Impl> impl_;
};

/// CLOCK_REALTIME now, nanoseconds since the epoch (the deadline clock).
[[nodiscard]] std::int64_t unix_now_ns();

}  // namespace pivot::dds
