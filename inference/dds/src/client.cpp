// The precondition client: request writer, client-id-filtered reply reader, pending calls.
#include "pivot/dds/client.hpp"

#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <map>
#include <mutex>
#include <random>
#include <thread>

#include "participant.hpp"
#include "preconditionPubSubTypes.h"

namespace pivot::dds {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

std::int64_t unix_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

namespace {

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", s);
  return buf;
}

// One spin-wait iteration's pause.
void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

struct Pending {
  std::promise<ScoreOutcome> promise;
  pivot_dds::ScoreRequest sample;  // kept for resending
  Clock::time_point sent;          // last (re)sent
  Clock::time_point expires;
  double timeout_s = 0;
  // When to send it again unanswered, and the wait after that (doubling).
  Clock::time_point resend_at = Clock::time_point::max();
  Clock::duration resend_every{};
};

}  // namespace

struct Client::Impl : public fdds::DataReaderListener, public fdds::DataWriterListener {
  ClientOptions options;
  fdds::DomainParticipant* participant = nullptr;
  fdds::DataWriter* writer = nullptr;
  fdds::DataReader* reader = nullptr;

  std::mutex mutex;  // pending, match state
  std::condition_variable cv;
  std::map<std::uint64_t, Pending> pending;
  int writer_matched = 0, reader_matched = 0;
  bool resend_due = false;
  Clock::time_point matched_at, resend_at;
  bool closing = false;
  std::atomic<std::uint64_t> next_id{1}, stray{0}, resent{0}, foreign{0};
  std::mutex write_mutex;  // one write at a time from the caller and timer threads
  std::thread timer;
  fdds::DataReader* health_reader = nullptr;
  fdds::DataReader* metrics_reader = nullptr;
  mutable std::mutex status_mutex;
  bool have_health = false, have_metrics = false;
  ServerHealth health;
  ServerMetrics metrics;

  void on_publication_matched(fdds::DataWriter*,
                              const fdds::PublicationMatchedStatus& info) override {
    std::lock_guard lock(mutex);
    writer_matched = info.current_count;
    if (info.current_count_change > 0) {
      // A server (re)appeared: send what is pending again once its reply writer has matched too.
      resend_due = true;
      matched_at = Clock::now();
      resend_at = matched_at + std::chrono::milliseconds(100);
    }
    cv.notify_all();
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& info) override {
    std::lock_guard lock(mutex);
    reader_matched = info.current_count;
    cv.notify_all();
  }

  void on_data_available(fdds::DataReader* r) override {
    if (r == health_reader) return take_health(r);
    if (r == metrics_reader) return take_metrics(r);
    pivot_dds::ScoreReply s;
    fdds::SampleInfo info;
    while (r->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (s.client_id() != options.client_id) {
        ++foreign;
        continue;
      }
      std::unique_lock lock(mutex);
      auto it = pending.find(s.request_id());
      if (it == pending.end()) {
        ++stray;
        continue;
      }
      Pending p = std::move(it->second);
      pending.erase(it);
      lock.unlock();
      ScoreOutcome o;
      o.reply.request_id = s.request_id();
      o.reply.status = static_cast<ReplyStatus>(s.status());
      o.reply.message = std::move(s.message());
      o.reply.probabilities = std::move(s.probabilities());
      o.reply.dynamics = std::move(s.dynamics());
      o.reply.model_version = std::move(s.model_version());
      o.reply.queue_ms = static_cast<double>(s.queue_ns()) / 1e6;
      o.reply.compute_ms = static_cast<double>(s.compute_ns()) / 1e6;
      o.reply.round_trip_ms =
          std::chrono::duration<double, std::milli>(Clock::now() - p.sent).count();
      p.promise.set_value(std::move(o));
    }
  }

  void take_health(fdds::DataReader* r) {
    pivot_dds::Health h;
    fdds::SampleInfo info;
    while (r->take_next_sample(&h, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard lock(status_mutex);
      have_health = true;
      health = {h.server_id(),
                h.model_name(),
                h.model_version(),
                h.ready(),
                static_cast<int>(h.max_batch()),
                static_cast<int>(h.workers()),
                static_cast<double>(h.uptime_ns()) / 1e9};
    }
  }
  void take_metrics(fdds::DataReader* r) {
    pivot_dds::Metrics m;
    fdds::SampleInfo info;
    while (r->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard lock(status_mutex);
      have_metrics = true;
      metrics = {m.requests(),
                 m.errors(),
                 m.parameters(),
                 m.batches(),
                 m.mean_batch_requests(),
                 m.mean_batch_parameters(),
                 m.queue_p50_ms(),
                 m.queue_p99_ms(),
                 m.compute_p50_ms(),
                 m.compute_p99_ms(),
                 m.requests_per_s(),
                 m.parameters_per_s(),
                 m.duplicates()};
    }
  }

  // Polls the reply of a call sent at `sent` until it is ready or options.poll_us have passed.
  void poll_for(const std::future<ScoreOutcome>& f, Clock::time_point sent) const {
    const auto until = sent + std::chrono::duration_cast<Clock::duration>(
                                  std::chrono::duration<double, std::micro>(options.poll_us));
    while (f.wait_for(std::chrono::seconds(0)) != std::future_status::ready && Clock::now() < until)
      cpu_relax();
  }

  bool write(pivot_dds::ScoreRequest* s) {
    std::lock_guard lock(write_mutex);
    return writer->write(s);  // bool in Fast DDS 2.9
  }

  // Expires timed-out calls and resends pending requests after a (re)match. Sleeps until the
  // earliest expiry or resend, at most kTimerPeriod; score_async wakes it only for a call that
  // expires sooner (timer_wake_at), so a client that is not timing out wakes 10 times a second.
  static constexpr auto kTimerPeriod = std::chrono::milliseconds(100);
  Clock::time_point timer_wake_at;  // under mutex
  Clock::duration max_resend_every{};

  void timer_loop() {
    std::unique_lock lock(mutex);
    while (!closing) {
      const auto before = Clock::now();
      auto wake = before + kTimerPeriod;
      // Resend times count only while a server is matched (the rematch resends the rest, and
      // notifies): a past resend time with no server would spin this loop.
      for (const auto& [id, p] : pending)
        wake = std::min({wake, p.expires, writer_matched > 0 ? p.resend_at : wake});
      // A resend past its time waits for the reply reader to match, which notifies.
      if (resend_due && resend_at > before) wake = std::min(wake, resend_at);
      timer_wake_at = wake;
      cv.wait_until(lock, wake);
      const auto now = Clock::now();
      for (auto it = pending.begin(); it != pending.end();) {
        if (now < it->second.expires && !closing) {
          ++it;
          continue;
        }
        ScoreOutcome o;
        o.status = logs::Status::error(
            closing ? "the client was closed before request " + std::to_string(it->first) +
                          " was answered"
                    : "timed out after " + seconds_text(it->second.timeout_s) +
                          " s waiting for the reply to request " + std::to_string(it->first));
        it->second.promise.set_value(std::move(o));
        it = pending.erase(it);
      }
      // Unanswered requests whose resend time came. Not while no server is matched: the rematch
      // below sends them all again.
      if (writer_matched > 0 && !closing) {
        std::vector<pivot_dds::ScoreRequest> again;
        for (auto& [id, p] : pending) {
          if (now < p.resend_at) continue;
          p.sent = now;
          p.resend_every = std::min(p.resend_every * 2, max_resend_every);
          p.resend_at = now + p.resend_every;
          again.push_back(p.sample);
        }
        if (!again.empty()) {
          lock.unlock();
          for (auto& s : again)
            if (write(&s)) ++resent;
          lock.lock();
        }
      }
      if (resend_due && now >= resend_at && writer_matched > 0 && reader_matched > 0) {
        resend_due = false;
        std::vector<pivot_dds::ScoreRequest> again;
        // Only what was sent before the match can have been missed by the new server.
        for (auto& [id, p] : pending) {
          if (p.sent >= matched_at) continue;
          p.sent = now;
          again.push_back(p.sample);
        }
        lock.unlock();
        for (auto& s : again) {
          if (write(&s)) ++resent;
        }
        lock.lock();
      }
    }
    for (auto& [id, p] : pending) {
      ScoreOutcome o;
      o.status = logs::Status::error("the client was closed before request " + std::to_string(id) +
                                     " was answered");
      p.promise.set_value(std::move(o));
    }
    pending.clear();
  }
};

Client::Client() = default;

Client::~Client() {
  if (!impl_) return;
  {
    std::lock_guard lock(impl_->mutex);
    impl_->closing = true;
  }
  impl_->cv.notify_all();
  if (impl_->timer.joinable()) impl_->timer.join();
  for (auto* r : {impl_->reader, impl_->health_reader, impl_->metrics_reader})
    if (r != nullptr) (void)r->set_listener(nullptr);
  if (impl_->writer != nullptr) (void)impl_->writer->set_listener(nullptr);
  internal::destroy_participant(impl_->participant);
}

logs::Status Client::create(const ClientOptions& o, std::unique_ptr<Client>* out) {
  PIVOT_RETURN_IF_ERROR(validate_transport(o.transport));
  if (!(o.poll_us >= 0) || o.poll_us > 1e6)
    return logs::Status::error("poll_us must be in 0..1e6 microseconds, not " +
                               std::to_string(o.poll_us));
  if (!(o.resend_after_s > 0) || !std::isfinite(o.resend_after_s))
    return logs::Status::error("resend_after_s must be a finite number of seconds > 0, not " +
                               std::to_string(o.resend_after_s));
  if (!(o.max_resend_interval_s > 0) || !std::isfinite(o.max_resend_interval_s))
    return logs::Status::error(
        "max_resend_interval_s must be a finite number of seconds > 0, not " +
        std::to_string(o.max_resend_interval_s));
  static std::atomic<int> counter{0};
  std::unique_ptr<Client> c(new Client());
  c->impl_ = std::make_unique<Impl>();
  Impl& s = *c->impl_;
  s.options = o;
  if (o.first_request_id != 0) {
    s.next_id = o.first_request_id;
  } else {
    std::random_device rd;
    const std::uint64_t r = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
    s.next_id = (r & ((std::uint64_t{1} << 62) - 1)) | 1;
  }
  s.max_resend_every = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(std::max(o.max_resend_interval_s, o.resend_after_s)));
  if (s.options.client_id.empty())
    s.options.client_id = internal::host_pid() + "-" + std::to_string(counter++);
  PIVOT_RETURN_IF_ERROR(internal::check_client_id(s.options.client_id));
  s.participant = internal::create_participant(o.transport, "pivot-client " + s.options.client_id);
  if (s.participant == nullptr)
    return logs::Status::error("could not create a DDS participant on domain " +
                               std::to_string(o.transport.domain));
  internal::Topics topics;
  PIVOT_RETURN_IF_ERROR(internal::create_topics(s.participant, &topics));
  fdds::ContentFilteredTopic* own_replies = nullptr;
  PIVOT_RETURN_IF_ERROR(internal::create_reply_filter(s.participant, topics.reply,
                                                      s.options.client_id, &own_replies));
  auto* pub = s.participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  auto* sub = s.participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!pub || !sub) return logs::Status::error("could not create the DDS publisher and subscriber");
  s.writer = pub->create_datawriter(topics.request, internal::stream_writer_qos(1024), &s);
  // Transient local, as the server's reply writer: see server.cpp. (A best-effort reader gets no
  // replies written before it matched; the request is sent again instead.)
  auto reply_qos = internal::stream_reader_qos(256);
  if (!o.transport.reliable) reply_qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  reply_qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  s.reader = sub->create_datareader(own_replies, reply_qos, &s);
  auto metrics_qos = internal::stream_reader_qos(1);
  metrics_qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  s.health_reader = sub->create_datareader(topics.health, internal::latched_reader_qos(), &s);
  s.metrics_reader = sub->create_datareader(topics.metrics, metrics_qos, &s);
  if (!s.writer || !s.reader || !s.health_reader || !s.metrics_reader)
    return logs::Status::error("could not create the DDS endpoints");
  s.timer = std::thread([&s] { s.timer_loop(); });
  *out = std::move(c);
  return logs::Status::ok();
}

logs::Status Client::wait_for_server(double timeout_s) {
  std::unique_lock lock(impl_->mutex);
  const bool ok = impl_->cv.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] {
    return impl_->writer_matched > 0 && impl_->reader_matched > 0;
  });
  if (ok) return logs::Status::ok();
  return logs::Status::error("no precondition server matched on domain " +
                             std::to_string(impl_->options.transport.domain) + " within " +
                             seconds_text(timeout_s) + " s");
}

std::future<ScoreOutcome> Client::score_async(const ScoreRequestView& r, double timeout_s) {
  Pending p;
  const std::uint64_t id = impl_->next_id++;
  auto& s = p.sample;
  s.request_id(id);
  s.client_id(impl_->options.client_id);
  s.model_name(r.model_name);
  s.model_version(r.model_version);
  s.object_xyz().assign(r.object_xyz.begin(), r.object_xyz.end());
  s.env_xyz().assign(r.env_xyz.begin(), r.env_xyz.end());
  s.param_dim(static_cast<uint32_t>(r.param_dim));
  s.params().assign(r.params.begin(), r.params.end());
  s.deadline_ns(r.deadline_unix_ns);
  p.timeout_s = timeout_s;
  p.sent = Clock::now();
  p.expires = Clock::now() +
              std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  p.resend_every = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(impl_->options.resend_after_s));
  p.resend_at = p.sent + p.resend_every;
  std::future<ScoreOutcome> f = p.promise.get_future();
  pivot_dds::ScoreRequest to_send = s;
  bool wake_timer = false;
  {
    std::lock_guard lock(impl_->mutex);
    wake_timer = std::min(p.expires, p.resend_at) < impl_->timer_wake_at;
    impl_->pending.emplace(id, std::move(p));
  }
  if (wake_timer) impl_->cv.notify_all();
  if (!impl_->write(&to_send)) {
    std::lock_guard lock(impl_->mutex);
    auto it = impl_->pending.find(id);
    if (it != impl_->pending.end()) {
      ScoreOutcome o;
      o.status = logs::Status::error("writing request " + std::to_string(id) + " failed");
      it->second.promise.set_value(std::move(o));
      impl_->pending.erase(it);
    }
  }
  return f;
}

logs::Status Client::score(const ScoreRequestView& r, double timeout_s, ScoreReply* out) {
  const auto sent = Clock::now();
  std::future<ScoreOutcome> f = score_async(r, timeout_s);
  if (impl_->options.poll_us > 0) impl_->poll_for(f, sent);
  ScoreOutcome o = f.get();
  if (!o.status.is_ok()) return o.status;
  *out = std::move(o.reply);
  return logs::Status::ok();
}

bool Client::server_health(ServerHealth* out) const {
  std::lock_guard lock(impl_->status_mutex);
  if (impl_->have_health) *out = impl_->health;
  return impl_->have_health;
}

bool Client::server_metrics(ServerMetrics* out) const {
  std::lock_guard lock(impl_->status_mutex);
  if (impl_->have_metrics) *out = impl_->metrics;
  return impl_->have_metrics;
}

const std::string& Client::client_id() const { return impl_->options.client_id; }
std::uint64_t Client::stray_replies() const { return impl_->stray.load(); }
std::uint64_t Client::resent_requests() const { return impl_->resent.load(); }
std::uint64_t Client::foreign_replies() const { return impl_->foreign.load(); }

}  // namespace pivot::dds
