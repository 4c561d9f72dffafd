// nfq_delay: packet-level latency and loss for the network-namespace tests (docs/faults.md,
// "Packet-level faults"). This kernel has no netem (docs/dds.md), so packets are diverted to
// userspace with an iptables NFQUEUE rule, e.g. in the plant's namespace
//     iptables -A OUTPUT -o <veth> -p udp -j NFQUEUE --queue-num 231
// and this tool, bound to that queue in the same namespace, holds each packet for --delay-ms
// before it gives the kernel the verdict NF_ACCEPT; with --loss P a seeded draw drops a packet
// (NF_DROP, at once) with probability P. The delay is constant, so release in arrival order is
// release in time order: one FIFO, one thread (libnetfilter_queue's handle is not thread-safe),
// and ppoll() sleeps until the next release or the next packet, whichever comes first.
//
// Stops by itself after --max-seconds, or on SIGINT/SIGTERM; held packets are then released
// (NF_ACCEPT) at once. Prints what it did at exit (packets, dropped, hold times, the kernel's
// own queue counters) and writes the same as JSON to --stats if given.
// Prints "nfq_delay: bound queue N" once the queue is bound: install the rule only after that
// (an NFQUEUE rule without a listener drops every packet).
#include <arpa/inet.h>
#include <libnetfilter_queue/libnetfilter_queue.h>
#include <linux/netfilter.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/socket.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <deque>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

namespace {

volatile std::sig_atomic_t g_signal = 0;
void on_signal(int sig) {
  g_signal = sig;
}

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct Held {
  std::uint32_t id;
  std::int64_t arrived_ns;
  std::int64_t release_ns;
};

struct State {
  nfq_q_handle* qh = nullptr;
  std::int64_t delay_ns = 0;
  double loss = 0.0;
  std::mt19937_64 rng;
  std::bernoulli_distribution drop{0.0};
  std::deque<Held> held;
  // Counters.
  long packets = 0;
  long accepted = 0;
  long dropped = 0;
  long verdict_errors = 0;
  long recv_enobufs = 0;
  long released_at_exit = 0;
  std::size_t max_held = 0;
  std::vector<double> hold_ms;  // actual hold time of each accepted packet (bounded)
};
constexpr std::size_t kMaxSamples = 2'000'000;

void verdict(State& s, std::uint32_t id, std::uint32_t v) {
  if (nfq_set_verdict(s.qh, id, v, 0, nullptr) < 0) ++s.verdict_errors;
}

void accept(State& s, const Held& h, std::int64_t now) {
  verdict(s, h.id, NF_ACCEPT);
  ++s.accepted;
  if (s.hold_ms.size() < kMaxSamples)
    s.hold_ms.push_back(static_cast<double>(now - h.arrived_ns) * 1e-6);
}

int on_packet(nfq_q_handle* /*qh*/, nfgenmsg* /*msg*/, nfq_data* nfa, void* data) {
  auto& s = *static_cast<State*>(data);
  const nfqnl_msg_packet_hdr* ph = nfq_get_msg_packet_hdr(nfa);
  if (ph == nullptr) return 0;
  const std::uint32_t id = ntohl(ph->packet_id);
  const std::int64_t now = monotonic_ns();
  ++s.packets;
  if (s.loss > 0.0 && s.drop(s.rng)) {
    verdict(s, id, NF_DROP);
    ++s.dropped;
    return 0;
  }
  const Held h{id, now, now + s.delay_ns};
  if (s.delay_ns <= 0) {
    accept(s, h, now);
  } else {
    s.held.push_back(h);
    s.max_held = std::max(s.max_held, s.held.size());
  }
  return 0;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// The kernel's counters for this queue (per network namespace): queue_dropped (queue full) and
// user_dropped (netlink socket overrun), as /proc/net/netfilter/nfnetlink_queue lists them.
nlohmann::json kernel_counters(unsigned queue) {
  std::ifstream in("/proc/net/netfilter/nfnetlink_queue");
  unsigned num = 0, portid = 0, total = 0, mode = 0, range = 0, qdrop = 0, udrop = 0, seq = 0;
  while (in >> num >> portid >> total >> mode >> range >> qdrop >> udrop >> seq) {
    in.ignore(1 << 10, '\n');
    if (num == queue) {
      return {{"queue_total", total}, {"queue_dropped", qdrop}, {"user_dropped", udrop}};
    }
  }
  return nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Hold every packet of an NFQUEUE for a fixed delay, optionally drop some (seeded)"};
  unsigned queue = 0;
  double delay_ms = 0.0, loss = 0.0, max_seconds = 60.0;
  std::uint64_t seed = 1;
  std::string stats_path;
  app.add_option("--queue", queue, "NFQUEUE number (iptables --queue-num)")
      ->required()
      ->check(CLI::Range(0u, 65535u));
  app.add_option("--delay-ms", delay_ms, "Delay of every accepted packet [ms]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10000.0));
  app.add_option("--loss", loss, "Probability of dropping a packet")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--seed", seed, "Seed of the loss draws")->capture_default_str();
  app.add_option("--max-seconds", max_seconds, "Stop by itself after this long [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 3600.0));
  app.add_option("--stats", stats_path, "Also write the counters as JSON to this file");
  CLI11_PARSE(app, argc, argv);

  State s;
  s.delay_ns = static_cast<std::int64_t>(delay_ms * 1e6);
  s.loss = loss;
  s.rng.seed(seed);
  s.drop = std::bernoulli_distribution(loss);
  // Wake-ups to the microsecond rather than the default 50 us timer slack.
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);

  // SIGINT/SIGTERM are blocked except inside ppoll(), so a signal cannot slip in between the
  // check of g_signal and the wait.
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigset_t block, wait_mask;
  sigemptyset(&block);
  sigaddset(&block, SIGINT);
  sigaddset(&block, SIGTERM);
  sigprocmask(SIG_BLOCK, &block, &wait_mask);
  sigdelset(&wait_mask, SIGINT);
  sigdelset(&wait_mask, SIGTERM);

  nfq_handle* h = nfq_open();
  if (h == nullptr) {
    std::fprintf(stderr, "nfq_delay: nfq_open: %s (needs CAP_NET_ADMIN)\n", std::strerror(errno));
    return 2;
  }
  s.qh = nfq_create_queue(h, static_cast<std::uint16_t>(queue), &on_packet, &s);
  if (s.qh == nullptr) {
    std::fprintf(stderr, "nfq_delay: cannot bind queue %u: %s (in use, or no CAP_NET_ADMIN)\n",
                 queue, std::strerror(errno));
    nfq_close(h);
    return 2;
  }
  // Metadata only: the verdict needs the packet id, not the payload.
  if (nfq_set_mode(s.qh, NFQNL_COPY_META, 0) < 0 || nfq_set_queue_maxlen(s.qh, 16384) < 0) {
    std::fprintf(stderr, "nfq_delay: cannot configure queue %u: %s\n", queue, std::strerror(errno));
    nfq_destroy_queue(s.qh);
    nfq_close(h);
    return 2;
  }
  const int fd = nfq_fd(h);
  const int rcvbuf = 4 << 20;
  setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  std::printf("nfq_delay: bound queue %u (delay %.3f ms, loss %.3f, seed %llu, max %.1f s)\n",
              queue, delay_ms, loss, static_cast<unsigned long long>(seed), max_seconds);
  std::fflush(stdout);

  const std::int64_t start = monotonic_ns();
  const std::int64_t end = start + static_cast<std::int64_t>(max_seconds * 1e9);
  std::vector<char> buf(1 << 16);
  const char* why = "max run time";
  for (;;) {
    std::int64_t now = monotonic_ns();
    while (!s.held.empty() && s.held.front().release_ns <= now) {
      accept(s, s.held.front(), now);
      s.held.pop_front();
    }
    if (g_signal != 0) {
      why = g_signal == SIGINT ? "SIGINT" : "SIGTERM";
      break;
    }
    if (now >= end) break;
    const std::int64_t wake = s.held.empty() ? end : std::min(end, s.held.front().release_ns);
    const std::int64_t wait = std::max<std::int64_t>(0, wake - now);
    const timespec ts{static_cast<time_t>(wait / 1'000'000'000),
                      static_cast<long>(wait % 1'000'000'000)};
    pollfd pfd{fd, POLLIN, 0};
    const int r = ppoll(&pfd, 1, &ts, &wait_mask);
    if (r < 0 && errno != EINTR) {
      std::fprintf(stderr, "nfq_delay: ppoll: %s\n", std::strerror(errno));
      why = "error";
      break;
    }
    if (r <= 0) continue;
    for (;;) {  // every message waiting on the socket
      const ssize_t n = recv(fd, buf.data(), buf.size(), MSG_DONTWAIT);
      if (n < 0) {
        if (errno == ENOBUFS) {  // the kernel overran the socket: some packets were lost to it
          ++s.recv_enobufs;
          continue;
        }
        break;  // EAGAIN: drained
      }
      nfq_handle_packet(h, buf.data(), static_cast<int>(n));
    }
  }
  const std::int64_t stop = monotonic_ns();
  for (const Held& held : s.held) {
    accept(s, held, stop);
    ++s.released_at_exit;
  }
  s.held.clear();
  const nlohmann::json kernel = kernel_counters(queue);
  nfq_destroy_queue(s.qh);
  nfq_close(h);

  double sum = 0.0;
  for (double v : s.hold_ms) sum += v;
  const double mean = s.hold_ms.empty() ? 0.0 : sum / static_cast<double>(s.hold_ms.size());
  const nlohmann::json j = {
      {"queue", queue},
      {"delay_ms", delay_ms},
      {"loss", loss},
      {"seed", seed},
      {"stopped_by", why},
      {"run_s", static_cast<double>(stop - start) * 1e-9},
      {"packets", s.packets},
      {"accepted", s.accepted},
      {"dropped", s.dropped},
      {"released_at_exit", s.released_at_exit},
      {"verdict_errors", s.verdict_errors},
      {"recv_enobufs", s.recv_enobufs},
      {"max_held", s.max_held},
      {"hold_ms",
       {{"mean", mean},
        {"min", s.hold_ms.empty() ? 0.0 : *std::min_element(s.hold_ms.begin(), s.hold_ms.end())},
        {"p50", percentile(s.hold_ms, 0.50)},
        {"p99", percentile(s.hold_ms, 0.99)},
        {"max", s.hold_ms.empty() ? 0.0 : *std::max_element(s.hold_ms.begin(), s.hold_ms.end())},
        {"total_s", sum * 1e-3}}},
      {"kernel", kernel}};
  std::printf(
      "nfq_delay: stopped (%s) after %.2f s: %ld packets, %ld accepted, %ld dropped, "
      "hold mean %.3f ms p50 %.3f ms p99 %.3f ms max %.3f ms, total delay applied %.3f s, "
      "verdict errors %ld, socket overruns %ld\n",
      why, j["run_s"].get<double>(), s.packets, s.accepted, s.dropped, mean,
      j["hold_ms"]["p50"].get<double>(), j["hold_ms"]["p99"].get<double>(),
      j["hold_ms"]["max"].get<double>(), sum * 1e-3, s.verdict_errors, s.recv_enobufs);
  if (!stats_path.empty()) std::ofstream(stats_path) << j.dump(2) << '\n';
  return 0;
}
