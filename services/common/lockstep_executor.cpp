// The lockstep executor: simulated time, deterministic (docs/architecture.md). At plant step k a
// node runs when k % divisor == 0: it waits for the samples of step k of every input due at k,
// delivers what its links hold for the step's simulated time, and steps. The clock emits step
// k first and steps last, so the plant advances only when the command due for k is in.
#include "common/executor.hpp"

namespace blf::svc {
namespace {

class LockstepExecutor : public Executor {
 public:
  using Executor::Executor;

  void run() override {
    const std::uint64_t steps = this->steps();
    const auto div = static_cast<std::uint64_t>(spec().divisor);
    // The clock runs steps 0..steps (the last only observes); the others 0..steps - 1.
    for (std::uint64_t k = 0; (is_clock() ? k <= steps : k < steps) && !runtime::stop_requested();
         k += div) {
      const double t = node::plant_step_time(k, s_.scenario().rates.plant_hz);
      const node::StepContext ctx = context(k, t);
      if (is_clock()) {
        node_.emit(ctx, links_.outbox());
        publish(ctx);
      }
      if (k < steps && !take_due(k)) break;
      const bool more = links_.run(ctx, fault::to_ns(t));
      publish(ctx);
      if (!more) break;
    }
    if (is_clock()) {
      // The last samples must reach every reader (the recorder included) before FINISHED ends
      // the run and this process deletes its writers. (Not when asked to stop: the launcher
      // gives 5 s before SIGKILL.)
      for (auto& out : ports_.outputs) {
        if (runtime::stop_requested()) break;
        if (!out->wait_acknowledged(std::chrono::seconds(2))) {
          spdlog::warn("the last {} not acknowledged within 2 s", bus::topic_name(out->topic()));
        }
      }
    } else if (ports_.inputs.empty()) {
      // Nothing to wait for (perception without obstacles): it ran through at once, and stays
      // until the plant has finished however long the flight takes.
      while (!stopping()) runtime::sleep_until_ns(runtime::monotonic_ns() + 50'000'000);
    } else {
      s_.linger();
    }
  }

 private:
  // Waits for the samples of step k of every input due at k. False if the run ends first.
  bool take_due(std::uint64_t k) {
    for (auto& in : ports_.inputs) {
      const node::InputSpec& spec = in->spec();
      if (spec.mission || k % static_cast<std::uint64_t>(spec.divisor) != 0) continue;
      const std::int64_t deadline =
          runtime::monotonic_ns() + static_cast<std::int64_t>(s_.input_timeout_s() * 1e9);
      for (;;) {
        // Data first: a sample already here is used even if the plant has just finished. Taken up
        // to the one of step k: a replay may already have sent later ones.
        while (!in->has_step(k) && in->take_one(links_, 0, true, k)) {
        }
        if (in->has_step(k)) break;
        if (stopping()) return false;
        if (runtime::monotonic_ns() > deadline) {
          throw ServiceError(std::string("no ") + bus::topic_name(spec.topic) + " for step " +
                             std::to_string(k) + " within " + std::to_string(s_.input_timeout_s()) +
                             " s");
        }
        s_.keep_alive();  // waiting for its input (the launcher watches the beats)
        in->wait(std::chrono::milliseconds(20));
      }
    }
    return true;
  }
};

}  // namespace

std::unique_ptr<Executor> make_lockstep_executor(Service& s, node::Node& n) {
  return std::make_unique<LockstepExecutor>(s, n);
}

}  // namespace blf::svc
