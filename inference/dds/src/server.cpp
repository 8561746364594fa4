// The precondition server: DDS entities, request validation, workers, health and metrics.
#include "pivot/dds/server.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "batcher.hpp"
#include "participant.hpp"
#include "pivot/dds/client.hpp"
#include "preconditionPubSubTypes.h"

namespace pivot::dds {

namespace fdds = eprosima::fastdds::dds;
using internal::Job;
using internal::SteadyTime;

namespace {

double ms_between(SteadyTime a, SteadyTime b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

// Clients whose reply filter the reply writer evaluates itself: none. Fast DDS 2.9 removes a
// leaving reader's writer-side filter without taking the writer's lock, so a reply written while
// a client left could evaluate a freed filter: the server crashed (SIGSEGV in
// ReaderFilterCollection::update_filter_info) in 2 of about 260 best-effort load tests run beside
// the rest of the suite. Later Fast DDS versions take the lock there. Each client's reader
// applies the filter instead (docs/serve.md).
constexpr std::uint32_t kMaxWriterFilters = 0;

// The first non-finite value of v, or -1.
long first_non_finite(const std::vector<float>& v) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) return static_cast<long>(i);
  return -1;
}

}  // namespace

struct Server::Impl : public fdds::DataReaderListener {
  ServerOptions options;
  std::shared_ptr<const inference::Model> model;
  std::string server_id;
  SteadyTime started = std::chrono::steady_clock::now();

  fdds::DomainParticipant* participant = nullptr;
  fdds::DataReader* request_reader = nullptr;
  fdds::DataWriter* reply_writer = nullptr;
  fdds::DataWriter* health_writer = nullptr;
  fdds::DataWriter* metrics_writer = nullptr;

  std::unique_ptr<internal::Batcher> batcher;
  std::vector<std::unique_ptr<inference::Engine>> engines;
  std::vector<std::thread> workers;
  std::thread metrics_thread;
  std::atomic<bool> stopping{false};
  bool stopped = false;
  std::mutex stop_mutex;

  // Metrics, under stats_mutex.
  mutable std::mutex stats_mutex;
  ServerMetrics totals;
  std::uint64_t batch_requests_sum = 0;
  std::vector<double> queue_ms_ring, compute_ms_ring;
  std::size_t ring_next = 0;
  std::function<void(const ServerMetrics&)> callback;
  std::condition_variable metrics_cv;
  std::mutex metrics_wait_mutex;
  ServerMetrics last_snapshot;
  SteadyTime last_snapshot_time = started;

  // The listener's own reply sample (one listener thread).
  pivot_dds::ScoreReply listener_reply;

  // Requests queued or computing, by held_key: a copy of one of them (a client sending an
  // unanswered request again) is dropped instead of computed twice. The replies of the last
  // kAnsweredReplies requests answered (at most kAnsweredFloats floats together) are kept too: a
  // copy of one of those (its reply lost, or the copy sent before the reply arrived) is answered
  // again from here. Under held_mutex, both: a request goes from held to answered in one step, so
  // a copy finds it in one or the other.
  static constexpr std::size_t kAnsweredReplies = 1024, kAnsweredFloats = std::size_t{4} << 20;
  std::mutex held_mutex;
  std::unordered_set<std::string> held;
  std::deque<std::pair<std::string, pivot_dds::ScoreReply>> answered;  // oldest first
  std::unordered_map<std::string, const pivot_dds::ScoreReply*> answered_by_key;
  std::size_t answered_floats = 0;
  // A copy has the same request id, client id and content; a request that reuses the ids with
  // other content (a restarted client numbering from the same id) is not one.
  static std::string held_key(const std::string& client_id, std::uint64_t request_id,
                              std::uint64_t content_hash) {
    return std::to_string(request_id) + '/' + std::to_string(content_hash) + '/' + client_id;
  }
  // No longer held; its reply, when given, kept for copies.
  void release(const Job& j, const pivot_dds::ScoreReply* reply = nullptr) {
    std::string key = held_key(j.client_id, j.request_id, j.content_hash);
    std::lock_guard lock(held_mutex);
    held.erase(key);
    if (reply == nullptr) return;
    auto floats = [](const pivot_dds::ScoreReply& r) {
      return r.probabilities().size() + r.dynamics().size();
    };
    answered_floats += floats(*reply);
    answered.emplace_back(key, *reply);
    answered_by_key[std::move(key)] = &answered.back().second;
    while (answered.size() > kAnsweredReplies ||
           (answered_floats > kAnsweredFloats && answered.size() > 1)) {
      answered_floats -= floats(answered.front().second);
      answered_by_key.erase(answered.front().first);
      answered.pop_front();
    }
  }

  ~Impl() override = default;

  void on_data_available(fdds::DataReader* reader) override;
  logs::Status validate(const pivot_dds::ScoreRequest& r, ReplyStatus* code) const;
  void send_error(const std::string& client_id, std::uint64_t request_id, ReplyStatus code,
                  const std::string& message, pivot_dds::ScoreReply* sample);
  void worker_loop(int index);
  void run_group(inference::Engine& engine, const std::vector<Job*>& group, SteadyTime start,
                 std::vector<float>& params, std::vector<float>& prob, std::vector<float>& dyn,
                 pivot_dds::ScoreReply* sample);
  void record(double queue_ms, double compute_ms, bool error, int params);
  void record_batch(std::size_t requests, int params);
  ServerMetrics snapshot(bool rates_since_start = false);
  void metrics_loop();
  void publish_health(bool ready);
  void shutdown();
};

void Server::Impl::record(double queue_ms, double compute_ms, bool error, int params) {
  std::lock_guard lock(stats_mutex);
  ++totals.requests;
  if (error) {
    ++totals.errors;
    return;
  }
  totals.parameters += static_cast<std::uint64_t>(params);
  constexpr std::size_t kRing = 4096;
  if (queue_ms_ring.size() < kRing) {
    queue_ms_ring.push_back(queue_ms);
    compute_ms_ring.push_back(compute_ms);
  } else {
    queue_ms_ring[ring_next] = queue_ms;
    compute_ms_ring[ring_next] = compute_ms;
    ring_next = (ring_next + 1) % kRing;
  }
}

void Server::Impl::record_batch(std::size_t requests, int /*params*/) {
  std::lock_guard lock(stats_mutex);
  ++totals.batches;
  batch_requests_sum += requests;
}

ServerMetrics Server::Impl::snapshot(bool rates_since_start) {
  std::lock_guard lock(stats_mutex);
  ServerMetrics m = totals;
  if (m.batches > 0) {
    m.mean_batch_requests =
        static_cast<double>(batch_requests_sum) / static_cast<double>(m.batches);
    m.mean_batch_parameters = static_cast<double>(m.parameters) / static_cast<double>(m.batches);
  }
  m.queue_p50_ms = percentile(queue_ms_ring, 0.5);
  m.queue_p99_ms = percentile(queue_ms_ring, 0.99);
  m.compute_p50_ms = percentile(compute_ms_ring, 0.5);
  m.compute_p99_ms = percentile(compute_ms_ring, 0.99);
  const SteadyTime now = std::chrono::steady_clock::now();
  if (rates_since_start) {
    const double up = ms_between(started, now) / 1e3;
    m.requests_per_s = static_cast<double>(m.requests) / up;
    m.parameters_per_s = static_cast<double>(m.parameters) / up;
    return m;
  }
  const double dt = ms_between(last_snapshot_time, now) / 1e3;
  if (dt > 0) {
    m.requests_per_s = static_cast<double>(m.requests - last_snapshot.requests) / dt;
    m.parameters_per_s = static_cast<double>(m.parameters - last_snapshot.parameters) / dt;
  }
  last_snapshot = m;
  last_snapshot_time = now;
  return m;
}

logs::Status Server::Impl::validate(const pivot_dds::ScoreRequest& r, ReplyStatus* code) const {
  const auto& c = model->config();
  *code = ReplyStatus::kWrongModel;
  if (!r.model_name().empty() && r.model_name() != c.model)
    return logs::Status::error("model '" + r.model_name() + "' is not served (this server has '" +
                               c.model + "')");
  if (!r.model_version().empty() && r.model_version() != c.version)
    return logs::Status::error("model version '" + r.model_version() +
                               "' is not served (this server has '" + c.version + "')");
  *code = ReplyStatus::kMalformed;
  const auto want_obj = static_cast<std::size_t>(c.n_object_points) * 3;
  const auto want_env = static_cast<std::size_t>(c.n_env_points) * 3;
  if (r.object_xyz().size() != want_obj)
    return logs::Status::error("object_xyz holds " + std::to_string(r.object_xyz().size()) +
                               " floats; the model wants " + std::to_string(c.n_object_points) +
                               " points x 3 = " + std::to_string(want_obj));
  if (r.env_xyz().size() != want_env)
    return logs::Status::error("env_xyz holds " + std::to_string(r.env_xyz().size()) +
                               " floats; the model wants " + std::to_string(c.n_env_points) +
                               " points x 3 = " + std::to_string(want_env));
  if (r.param_dim() != static_cast<std::uint32_t>(c.param_dim))
    return logs::Status::error("param_dim is " + std::to_string(r.param_dim()) +
                               "; the model wants " + std::to_string(c.param_dim));
  if (r.params().size() % static_cast<std::size_t>(c.param_dim) != 0)
    return logs::Status::error("params holds " + std::to_string(r.params().size()) +
                               " floats, not a multiple of param_dim " +
                               std::to_string(c.param_dim));
  const std::size_t n = r.params().size() / static_cast<std::size_t>(c.param_dim);
  if (n > static_cast<std::size_t>(options.max_request_params)) {
    *code = ReplyStatus::kTooLarge;
    return logs::Status::error("request has " + std::to_string(n) +
                               " parameter vectors; this server accepts at most " +
                               std::to_string(options.max_request_params));
  }
  if (long i = first_non_finite(r.object_xyz()); i >= 0)
    return logs::Status::error("object point " + std::to_string(i / 3) + " is not finite");
  if (long i = first_non_finite(r.env_xyz()); i >= 0)
    return logs::Status::error("environment point " + std::to_string(i / 3) + " is not finite");
  if (long i = first_non_finite(r.params()); i >= 0)
    return logs::Status::error("parameter vector " + std::to_string(i / c.param_dim) +
                               " is not finite");
  // A negative deadline is no Unix time (and INT64_MIN would overflow the lateness below).
  if (r.deadline_ns() < 0)
    return logs::Status::error("deadline_ns is " + std::to_string(r.deadline_ns()) +
                               "; it must be 0 (none) or a Unix time in nanoseconds");
  if (r.deadline_ns() != 0 && r.deadline_ns() < unix_now_ns()) {
    *code = ReplyStatus::kDeadlineExceeded;
    return logs::Status::error("deadline passed " +
                               std::to_string((unix_now_ns() - r.deadline_ns()) / 1000000) +
                               " ms before the request arrived");
  }
  return logs::Status::ok();
}

void Server::Impl::send_error(const std::string& client_id, std::uint64_t request_id,
                              ReplyStatus code, const std::string& message,
                              pivot_dds::ScoreReply* s) {
  s->request_id(request_id);
  s->client_id(client_id);
  s->status(static_cast<int32_t>(code));
  s->message("request " + std::to_string(request_id) + ": " + message);
  s->probabilities().clear();
  s->dynamics().clear();
  s->model_version(model->config().version);
  s->queue_ns(0);
  s->compute_ns(0);
  (void)reply_writer->write(s);  // bool in Fast DDS 2.9; a lost error reply times out the client
  record(0, 0, true, 0);
}

void Server::Impl::on_data_available(fdds::DataReader* reader) {
  pivot_dds::ScoreRequest r;
  fdds::SampleInfo info;
  while (reader->take_next_sample(&r, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;
    const SteadyTime received = std::chrono::steady_clock::now();
    if (stopping.load()) {
      send_error(r.client_id(), r.request_id(), ReplyStatus::kShuttingDown,
                 "the server is shutting down", &listener_reply);
      continue;
    }
    // A copy of a request held (dropped) or answered lately (answered again, not computed).
    const std::uint64_t scene = internal::scene_hash(r.object_xyz(), r.env_xyz());
    const std::uint64_t content = internal::content_hash(scene, r.param_dim(), r.params());
    const std::string key = held_key(r.client_id(), r.request_id(), content);
    bool copy = false, again = false;
    {
      std::lock_guard lock(held_mutex);
      copy = held.count(key) > 0;
      if (!copy) {
        auto it = answered_by_key.find(key);
        if (it != answered_by_key.end()) {
          copy = again = true;
          listener_reply = *it->second;
        }
      }
    }
    if (copy) {
      if (again) (void)reply_writer->write(&listener_reply);
      std::lock_guard stats(stats_mutex);
      ++totals.duplicates;
      continue;
    }
    ReplyStatus code = ReplyStatus::kOk;
    if (logs::Status st = validate(r, &code); !st.is_ok()) {
      send_error(r.client_id(), r.request_id(), code, st.message(), &listener_reply);
      continue;
    }
    {
      // Only this thread makes a request held, so it is not held yet.
      std::lock_guard lock(held_mutex);
      held.insert(key);
    }
    Job job;
    job.request_id = r.request_id();
    job.client_id = std::move(r.client_id());
    job.n = static_cast<int>(r.params().size() / r.param_dim());
    job.object_xyz = std::move(r.object_xyz());
    job.env_xyz = std::move(r.env_xyz());
    job.params = std::move(r.params());
    job.deadline_ns = r.deadline_ns();
    job.received = received;
    job.scene_hash = scene;
    job.content_hash = content;
    batcher->push(std::move(job));
  }
}

void Server::Impl::worker_loop(int index) {
  inference::Engine& engine = *engines[static_cast<std::size_t>(index)];
  const int pd = model->config().param_dim;
  std::vector<float> params, prob, dyn;
  params.reserve(static_cast<std::size_t>(options.max_batch * pd));
  pivot_dds::ScoreReply sample;
  std::vector<Job> batch;
  std::vector<Job*> group;
  std::vector<bool> done;
  while (batcher->pop_batch(&batch)) {
    const SteadyTime start = std::chrono::steady_clock::now();
    int batch_params = 0;
    for (const Job& j : batch) batch_params += j.n;
    record_batch(batch.size(), batch_params);
    // Requests sharing a scene are scored together: one set_scene, their parameters concatenated.
    done.assign(batch.size(), false);
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (done[i]) continue;
      group.clear();
      for (std::size_t k = i; k < batch.size(); ++k) {
        if (done[k] || !internal::same_scene(batch[i], batch[k])) continue;
        done[k] = true;
        if (batch[k].deadline_ns != 0 && batch[k].deadline_ns < unix_now_ns()) {
          send_error(batch[k].client_id, batch[k].request_id, ReplyStatus::kDeadlineExceeded,
                     "deadline passed " +
                         std::to_string((unix_now_ns() - batch[k].deadline_ns) / 1000000) +
                         " ms before the request could be computed (queued " +
                         std::to_string(ms_between(batch[k].received, start)) + " ms)",
                     &sample);
          release(batch[k]);
          continue;
        }
        group.push_back(&batch[k]);
      }
      if (!group.empty()) run_group(engine, group, start, params, prob, dyn, &sample);
    }
  }
}

void Server::Impl::run_group(inference::Engine& engine, const std::vector<Job*>& group,
                             SteadyTime start, std::vector<float>& params, std::vector<float>& prob,
                             std::vector<float>& dyn, pivot_dds::ScoreReply* s) {
  const auto& c = model->config();
  const int pd = c.param_dim;
  const SteadyTime t0 = std::chrono::steady_clock::now();
  logs::Status st = engine.set_scene(group[0]->object_xyz.data(), c.n_object_points,
                                     group[0]->env_xyz.data(), c.n_env_points);
  params.clear();
  for (const Job* j : group) params.insert(params.end(), j->params.begin(), j->params.end());
  const int total = static_cast<int>(params.size()) / pd;
  prob.resize(static_cast<std::size_t>(total));
  dyn.resize(c.dynamics_head ? static_cast<std::size_t>(total) * 3 : 0);
  for (int at = 0; st.is_ok() && at < total; at += engine.max_batch()) {
    const int n = std::min(engine.max_batch(), total - at);
    st = engine.score(params.data() + static_cast<std::size_t>(at) * pd, n, prob.data() + at,
                      nullptr,
                      c.dynamics_head ? dyn.data() + static_cast<std::size_t>(at) * 3 : nullptr);
  }
  const SteadyTime t1 = std::chrono::steady_clock::now();
  const auto compute_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
  int at = 0;
  for (const Job* j : group) {
    if (!st.is_ok()) {
      send_error(j->client_id, j->request_id, ReplyStatus::kInternal, st.message(), s);
      release(*j);
      continue;
    }
    s->request_id(j->request_id);
    s->client_id(j->client_id);
    s->status(0);
    s->message("");
    s->probabilities().assign(prob.begin() + at, prob.begin() + at + j->n);
    if (c.dynamics_head)
      s->dynamics().assign(dyn.begin() + at * 3, dyn.begin() + (at + j->n) * 3);
    else
      s->dynamics().clear();
    s->model_version(c.version);
    const auto queue_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(start - j->received).count();
    s->queue_ns(queue_ns);
    s->compute_ns(compute_ns);
    (void)reply_writer->write(s);
    release(*j, s);
    record(static_cast<double>(queue_ns) / 1e6, static_cast<double>(compute_ns) / 1e6, false, j->n);
    at += j->n;
  }
}

void Server::Impl::publish_health(bool ready) {
  pivot_dds::Health h;
  h.server_id(server_id);
  h.model_name(model->config().model);
  h.model_version(model->config().version);
  h.ready(ready);
  h.max_batch(static_cast<uint32_t>(options.max_batch));
  h.workers(static_cast<uint32_t>(options.workers));
  h.uptime_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                  std::chrono::steady_clock::now() - started)
                  .count());
  (void)health_writer->write(&h);
}

void Server::Impl::metrics_loop() {
  std::unique_lock lock(metrics_wait_mutex);
  const auto period = std::chrono::duration<double>(options.metrics_period_s);
  while (!metrics_cv.wait_for(lock, period, [&] { return stopping.load(); })) {
    const ServerMetrics m = snapshot();
    pivot_dds::Metrics out;
    out.server_id(server_id);
    out.requests(m.requests);
    out.errors(m.errors);
    out.parameters(m.parameters);
    out.batches(m.batches);
    out.mean_batch_requests(m.mean_batch_requests);
    out.mean_batch_parameters(m.mean_batch_parameters);
    out.queue_p50_ms(m.queue_p50_ms);
    out.queue_p99_ms(m.queue_p99_ms);
    out.compute_p50_ms(m.compute_p50_ms);
    out.compute_p99_ms(m.compute_p99_ms);
    out.requests_per_s(m.requests_per_s);
    out.parameters_per_s(m.parameters_per_s);
    out.duplicates(m.duplicates);
    (void)metrics_writer->write(&out);
    publish_health(true);
    std::function<void(const ServerMetrics&)> cb;
    {
      std::lock_guard l(stats_mutex);
      cb = callback;
    }
    if (cb) cb(m);
  }
}

void Server::Impl::shutdown() {
  std::lock_guard lock(stop_mutex);
  if (stopped) return;
  stopped = true;
  {
    std::lock_guard l(metrics_wait_mutex);
    stopping.store(true);
  }
  metrics_cv.notify_all();
  if (batcher) batcher->close();
  for (auto& w : workers) w.join();
  if (metrics_thread.joinable()) metrics_thread.join();
  if (participant != nullptr) {
    if (health_writer != nullptr) publish_health(false);
    if (reply_writer != nullptr) (void)reply_writer->wait_for_acknowledgments({1, 0});
    if (health_writer != nullptr) (void)health_writer->wait_for_acknowledgments({0, 200000000});
    if (request_reader != nullptr) (void)request_reader->set_listener(nullptr);
    internal::destroy_participant(participant);
    participant = nullptr;
  }
}

Server::Server() = default;
Server::~Server() { stop(); }
void Server::stop() {
  if (impl_) impl_->shutdown();
}

void Server::set_metrics_callback(std::function<void(const ServerMetrics&)> callback) {
  std::lock_guard lock(impl_->stats_mutex);
  impl_->callback = std::move(callback);
}

ServerMetrics Server::metrics() const { return impl_->snapshot(true); }

logs::Status Server::create(std::shared_ptr<const inference::Model> model, const ServerOptions& o,
                            std::unique_ptr<Server>* out) {
  if (!model) return logs::Status::error("no model given");
  PIVOT_RETURN_IF_ERROR(validate_transport(o.transport));
  if (o.max_batch < 1) return logs::Status::error("max_batch must be >= 1");
  if (!(o.max_delay_ms >= 0)) return logs::Status::error("max_delay_ms must be >= 0");
  if (o.workers < 1 || o.workers > 64) return logs::Status::error("workers must be in 1..64");
  if (o.max_request_params < 1) return logs::Status::error("max_request_params must be >= 1");
  if (!(o.metrics_period_s > 0)) return logs::Status::error("metrics_period_s must be > 0");
  std::unique_ptr<Server> server(new Server());
  server->impl_ = std::make_unique<Impl>();
  Impl& s = *server->impl_;
  s.options = o;
  s.model = model;
  s.server_id = o.server_id.empty() ? internal::host_pid() : o.server_id;
  for (int i = 0; i < o.workers; ++i) {
    inference::EngineOptions eo;
    eo.isa = o.isa;
    eo.threads = 1;
    eo.max_batch = o.max_batch;
    std::unique_ptr<inference::Engine> engine;
    PIVOT_RETURN_IF_ERROR(inference::Engine::create(model, eo, &engine));
    s.engines.push_back(std::move(engine));
  }
  s.batcher = std::make_unique<internal::Batcher>(o.max_batch, o.max_delay_ms);

  s.participant = internal::create_participant(o.transport, "pivot-serve " + s.server_id);
  if (s.participant == nullptr)
    return logs::Status::error("could not create a DDS participant on domain " +
                               std::to_string(o.transport.domain));
  internal::Topics topics;
  PIVOT_RETURN_IF_ERROR(internal::create_topics(s.participant, &topics));
  auto* pub = s.participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  auto* sub = s.participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!pub || !sub) return logs::Status::error("could not create the DDS publisher and subscriber");
  // Replies are kept for late-matching readers (transient local): a client's reader can match
  // this writer a moment after the client already sees the server, and a reply written in that
  // moment would otherwise be lost (the client filters out the other clients' replies). That
  // holds for reliable readers; a best-effort client sends such a request again.
  auto reply_qos = internal::stream_writer_qos(256);
  reply_qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  // Clients' readers filter on their client id; the writer does not (kMaxWriterFilters).
  reply_qos.writer_resource_limits().reader_filters_allocation.maximum = kMaxWriterFilters;
  s.reply_writer = pub->create_datawriter(topics.reply, reply_qos);
  s.health_writer = pub->create_datawriter(topics.health, internal::latched_writer_qos());
  auto metrics_qos = internal::stream_writer_qos(1);
  metrics_qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  s.metrics_writer = pub->create_datawriter(topics.metrics, metrics_qos);
  if (!s.reply_writer || !s.health_writer || !s.metrics_writer)
    return logs::Status::error("could not create the DDS writers");
  for (int i = 0; i < o.workers; ++i) s.workers.emplace_back([&s, i] { s.worker_loop(i); });
  auto request_qos = internal::stream_reader_qos(1024);
  if (!o.transport.reliable) request_qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  s.request_reader = sub->create_datareader(topics.request, request_qos, &s);
  if (!s.request_reader) return logs::Status::error("could not create the request reader");
  s.metrics_thread = std::thread([&s] { s.metrics_loop(); });
  s.publish_health(true);
  *out = std::move(server);
  return logs::Status::ok();
}

}  // namespace pivot::dds
