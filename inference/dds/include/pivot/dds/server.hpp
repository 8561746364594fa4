// The precondition server (docs/serve.md): serves one Model over DDS. A listener takes requests,
// rejects bad ones at once with an error reply, and queues the rest; a dynamic batcher lets each
// worker thread (one Engine each) take up to max_batch parameters of queued requests, waiting at
// most max_delay for more, and scores requests sharing a scene in one engine call. Health and
// metrics are published on their own topics.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "pivot/dds/transport.hpp"
#include "pivot/inference/engine.hpp"
#include "pivot/logs/status.hpp"

namespace pivot::dds {

/// Copyable plain data.
struct ServerOptions {
  TransportOptions transport;
  int max_batch = 256;            ///< parameters per engine call (and per batch), >= 1
  /// Longest a request waits for others to batch with, >= 0. The default 0 batches what queued
  /// while the workers were busy and adds no delay to a request that finds a worker idle.
  double max_delay_ms = 0.0;
  int workers = 1;                ///< worker threads, one Engine (1 thread) each, 1..64
  int max_request_params = 4096;  ///< larger requests get kTooLarge, >= 1
  double metrics_period_s = 1.0;  ///< metrics topic (and callback) period, > 0
  inference::Isa isa = inference::Isa::kAuto;
  std::string server_id;  ///< "" = "<hostname>-<pid>"
};

/// Move-only owner of the DDS entities and threads; stop() (or the destructor) shuts down
/// gracefully: new requests get kShuttingDown, queued ones are computed and answered.
class Server {
 public:
  /// Builds the engines, the DDS participant and topics, starts the workers and announces
  /// readiness. Errors: bad options (naming the field), engine creation, DDS set-up failures.
  [[nodiscard]] static logs::Status create(std::shared_ptr<const inference::Model> model,
                                           const ServerOptions& options,
                                           std::unique_ptr<Server>* out);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Called on the metrics thread after each period's snapshot (e.g. for a progress line).
  void set_metrics_callback(std::function<void(const ServerMetrics&)> callback);
  /// A snapshot now; its rates are averages since the server started.
  [[nodiscard]] ServerMetrics metrics() const;
  /// Graceful shutdown; idempotent. Returns once every queued request has been answered.
  void stop();

  struct Impl;

 private:
  Server();
  std::unique_ptr<Impl> impl_;
};

}  // namespace pivot::dds
