// The real-time executor: wall-clock loops with zero-order hold (docs/architecture.md).
//  - clock: a loop at the plant rate with absolute-deadline sleeps. It emits step k at its
//    release time, takes commands until the one for k is in or 90 % of the period has passed,
//    and steps on the newest (an older one is held).
//  - periodic: a loop at the node's rate on the latest of each input, once every input has
//    been received; its time is its clock input's newest, advanced by the wall time since.
//  - on input: runs on each sample of its first input whose step % divisor == 0, with the
//    latest of the others held; a watchdog runs it when that input stops.
#include <algorithm>

#include "common/executor.hpp"

namespace blf::svc {
namespace {

class RealTimeExecutor : public Executor {
 public:
  using Executor::Executor;

  void run() override {
    switch (spec().trigger) {
      case node::Trigger::kClock:
        run_clock();
        break;
      case node::Trigger::kPeriodic:
        run_periodic();
        break;
      case node::Trigger::kOnInput:
        run_on_input();
        break;
    }
  }

 private:
  std::int64_t period_ns() const { return static_cast<std::int64_t>(1e9 / spec().rate_hz); }

  // The latest plant step the run can be at, which bounds the input stamps accepted: simulated
  // time runs with the wall clock from the flight's start, after this service's own start; one
  // started mid-flight (--join, a restart) cannot tell (-1).
  long long bound_step() const {
    if (s_.joining()) return -1;
    const double up_s = static_cast<double>(runtime::monotonic_ns() - s_.started_ns()) * 1e-9;
    return static_cast<long long>(up_s * s_.scenario().rates.plant_hz);
  }

  // Input ages: from the newest delivered sample's origin to now.
  void add_ages(std::int64_t now) {
    for (const auto& in : ports_.inputs) {
      if (in->spec().mission) continue;
      if (const msg::Provenance* p = links_.last_delivered(in->spec().topic)) {
        loop_.input_age(bus::topic_name(in->spec().topic)).add(now - p->state_wall_time_ns);
      }
    }
  }

  void run_clock() {
    const double plant_hz = s_.scenario().rates.plant_hz;
    const std::uint64_t steps = this->steps();
    const std::int64_t period = period_ns();
    runtime::Samples chain;  // VehicleState published -> RotorCommand received
    long held_steps = 0;     // steps flown on a held (older) command
    std::int64_t next = runtime::monotonic_ns();
    for (std::uint64_t k = 0; k <= steps && !runtime::stop_requested(); ++k) {
      runtime::sleep_until_ns(next);
      loop_.tick(runtime::monotonic_ns());
      const node::StepContext ctx = context(k, node::plant_step_time(k, plant_hz));
      node_.emit(ctx, links_.outbox());
      publish(ctx);
      if (k < steps) {
        const std::int64_t deadline = next + period * 9 / 10;
        bool current = false;
        for (std::int64_t now = runtime::monotonic_ns(); !current && now < deadline;
             now = runtime::monotonic_ns()) {
          for (auto& in : ports_.inputs) {
            if (!in->wait(std::chrono::nanoseconds(deadline - now))) continue;
            while (in->take_one(links_, runtime::monotonic_ns(), false, k)) {
              if (!in->last_accepted()) continue;  // refused: counted by the links
              chain.add(runtime::monotonic_ns() - in->newest().state_wall_time_ns);
              current = in->newest().sim_step == k;
            }
          }
        }
        if (!current) ++held_steps;
      }
      const bool more = links_.run(ctx, runtime::monotonic_ns());
      publish(ctx);
      if (!more) break;
      next += period;
      if (runtime::monotonic_ns() > next) loop_.missed_deadline();
    }
    extra_["state_to_rotor_command_latency_ms"] = chain.summary_ms();
    extra_["state_to_rotor_command_latency_quantiles_ms"] = chain.quantiles_ms();
    extra_["steps_on_held_command"] = held_steps;
  }

  void run_periodic() {
    const std::int64_t period = period_ns();
    InputPort* clock_in = nullptr;
    for (auto& in : ports_.inputs) {
      if (!in->spec().mission && clock_in == nullptr) clock_in = in.get();
    }
    std::int64_t next = runtime::monotonic_ns();
    while (!stopping()) {
      runtime::sleep_until_ns(next);
      const std::int64_t now = runtime::monotonic_ns();
      loop_.tick(now);
      bool ready = true;
      for (auto& in : ports_.inputs) {
        if (in->spec().mission) continue;
        in->take_all(links_, now, false, bound_step());
        ready = ready && in->received_all();
      }
      links_.deliver(now);
      // A node without inputs (perception without obstacles) has nothing to do; the others wait
      // until their clock input has come through its link once.
      ready = ready && clock_in != nullptr && links_.last_delivered(clock_in->spec().topic);
      if (ready) {
        const msg::Provenance& c = clock_in->newest();
        // The node's time: its clock input's newest, advanced by the wall time since it came.
        const double t = c.sim_time_s + static_cast<double>(now - c.state_wall_time_ns) * 1e-9;
        add_ages(now);
        const node::StepContext ctx = context(c.sim_step, t);
        links_.step(ctx);
        publish(ctx);
      } else {
        s_.heartbeat(clock_in != nullptr ? clock_in->newest().sim_step : 0);
      }
      next += period;
      if (runtime::monotonic_ns() > next) loop_.missed_deadline();
    }
  }

  void run_on_input() {
    const double plant_hz = s_.scenario().rates.plant_hz;
    const std::int64_t period = period_ns();
    const auto div = static_cast<std::uint64_t>(spec().divisor);
    InputPort* trigger = nullptr;
    for (auto& in : ports_.inputs) {
      if (!in->spec().mission && trigger == nullptr) trigger = in.get();
    }
    if (trigger == nullptr) throw ServiceError(spec().name + ": runs on input, but has none");
    const auto wait =
        spec().watchdog_s > 0.0
            ? std::chrono::nanoseconds(static_cast<std::int64_t>(spec().watchdog_s * 1e9))
            : std::chrono::nanoseconds(50'000'000);
    std::int64_t last_run = 0, last_input = 0, last_watchdog = 0;
    while (!stopping()) {
      const bool got = trigger->wait(wait);
      // The input stopped, or only refused samples came (a flood of them must not hold the
      // watchdog off). Keep running (the failsafe) from the last accepted one's time advanced
      // by the wall clock, at the watchdog's rate.
      if (const std::int64_t quiet_since = runtime::monotonic_ns();
          spec().watchdog_s > 0.0 && last_input > 0 && !stopping() &&
          quiet_since - std::max(last_input, last_watchdog) >= wait.count()) {
        const msg::Provenance& p = trigger->newest();
        const double t = node::plant_step_time(p.sim_step, plant_hz) +
                         static_cast<double>(quiet_since - last_input) * 1e-9;
        const node::StepContext ctx = context(p.sim_step, t);
        links_.run(ctx, quiet_since);
        publish(ctx);
        last_watchdog = quiet_since;
      }
      if (!got) {
        s_.keep_alive();  // waiting for its input (the launcher watches the beats)
        continue;
      }
      for (auto& in : ports_.inputs) {  // the held inputs first
        if (in.get() != trigger && !in->spec().mission) {
          in->take_all(links_, runtime::monotonic_ns(), false, bound_step());
        }
      }
      while (trigger->take_one(links_, runtime::monotonic_ns(), false, bound_step())) {
        if (!trigger->last_accepted()) continue;  // refused: it triggers nothing
        last_input = runtime::monotonic_ns();
        const msg::Provenance p = trigger->newest();
        if (p.sim_step % div != 0) continue;
        bool ready = true;
        for (auto& in : ports_.inputs) {
          if (!in->spec().mission) ready = ready && in->received_all();
        }
        if (!ready) continue;
        const std::int64_t now = runtime::monotonic_ns();
        links_.deliver(now);
        loop_.tick(now);
        if (last_run > 0 && now - last_run > period + period / 2) loop_.missed_deadline();
        last_run = now;
        add_ages(now);
        const node::StepContext ctx =
            context(p.sim_step, node::plant_step_time(p.sim_step, plant_hz));
        links_.step(ctx);
        publish(ctx);
      }
    }
  }
};

}  // namespace

std::unique_ptr<Executor> make_realtime_executor(Service& s, node::Node& n) {
  return std::make_unique<RealTimeExecutor>(s, n);
}

}  // namespace blf::svc
