#include "outputs.hpp"

#include <cerrno>
#include <charconv>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace blf {

namespace {
constexpr std::size_t kChunkNumbers = 512 * 48;  // about 512 rows
constexpr std::size_t kMaxChunksQueued = 64;     // then write() waits: no row is dropped
}  // namespace

// The file and the thread that formats the rows handed over and writes them.
class TrajectoryCsv::Writer {
 public:
  explicit Writer(const std::filesystem::path& file) : file_(file), out_(file) {
    if (!out_)
      throw std::runtime_error("cannot write " + file.string() + ": " + std::strerror(errno));
    out_.precision(17);
  }
  ~Writer() {
    try {
      finish();
    } catch (const std::exception&) {  // the owner's close() reports it
    }
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  std::ofstream& header() { return out_; }
  void start() {
    thread_ = std::thread([this] { loop(); });
  }

  // Queues `chunk` (it comes back empty, with a recycled buffer). Throws if a write has failed.
  void push(std::vector<double>& chunk) {
    std::unique_lock lock(mutex_);
    space_.wait(lock, [&] { return queued_.size() < kMaxChunksQueued || !error_.empty(); });
    throw_if_failed();
    queued_.push_back(std::move(chunk));
    chunk.clear();
    if (!spare_.empty()) {
      chunk.swap(spare_.back());
      spare_.pop_back();
    }
    work_.notify_one();
  }

  // Writes what is queued, flushes, closes and joins; throws naming the file if anything failed.
  void finish() {
    {
      const std::lock_guard lock(mutex_);
      if (closing_) {
        throw_if_failed();
        return;
      }
      closing_ = true;
    }
    work_.notify_one();
    if (thread_.joinable()) thread_.join();
    out_.flush();
    out_.close();
    const std::lock_guard lock(mutex_);
    if (!out_ && error_.empty()) error_ = std::strerror(errno);
    throw_if_failed();
  }

 private:
  void throw_if_failed() const {
    if (!error_.empty()) throw std::runtime_error("cannot write " + file_.string() + ": " + error_);
  }

  void loop() {
    std::string text;
    std::unique_lock lock(mutex_);
    for (;;) {
      work_.wait(lock, [&] { return !queued_.empty() || closing_; });
      if (queued_.empty()) return;
      std::vector<double> chunk = std::move(queued_.front());
      queued_.pop_front();
      lock.unlock();
      format(chunk, text);
      out_.write(text.data(), static_cast<std::streamsize>(text.size()));
      const bool failed = !out_;
      lock.lock();
      chunk.clear();
      spare_.push_back(std::move(chunk));
      if (failed && error_.empty()) error_ = std::strerror(errno);
      space_.notify_one();
    }
  }

  // Each number as printf's %.17g would print it (std::to_chars with a precision is specified
  // so, and is several times faster than a stream): the text, and so the files' digests, are
  // those of the stream with precision(17) this replaced.
  // A chunk is rows, each its count of numbers and then the numbers.
  static void format(const std::vector<double>& chunk, std::string& text) {
    text.clear();
    char buf[32];
    for (std::size_t i = 0; i < chunk.size();) {
      const auto n = static_cast<std::size_t>(chunk[i++]);
      for (std::size_t k = 0; k < n; ++k, ++i) {
        if (k > 0) text += ',';
        const auto res =
            std::to_chars(buf, buf + sizeof buf, chunk[i], std::chars_format::general, 17);
        text.append(buf, res.ptr);
      }
      text += '\n';
    }
  }

  std::filesystem::path file_;
  std::ofstream out_;  // the header from the caller's thread, then the rows from thread_ only
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable work_, space_;
  std::deque<std::vector<double>> queued_;
  std::vector<std::vector<double>> spare_;
  std::string error_;  // the first failure
  bool closing_ = false;
};

TrajectoryCsv::TrajectoryCsv(const std::filesystem::path& file, const Scenario& s,
                             bool controller_columns)
    : controller_columns_(controller_columns),
      filter_columns_(controller_columns && s.position_options.safety_filter.enabled) {
  writer_ = std::make_unique<Writer>(file);
  std::ofstream& out = writer_->header();
  out << "t_s,px_m,py_m,pz_m,vx_m_s,vy_m_s,vz_m_s,roll_rad,pitch_rad,yaw_rad,"
         "wx_rad_s,wy_rad_s,wz_rad_s,rotor1_rad_s,rotor2_rad_s,rotor3_rad_s,rotor4_rad_s";
  for (const auto& o : s.obstacles) {
    const std::string p = "obs" + std::to_string(o.id);
    out << ',' << p << "_x_m," << p << "_y_m," << p << "_z_m";
  }
  if (controller_columns_) {
    out << ",e1x_m,e1y_m,e1z_m,fq_hat,thrust_sp_N,roll_sp_rad,pitch_sp_rad";
    for (const auto& o : s.obstacles) out << ",gamma" << o.id;
  }
  if (filter_columns_) {
    out << ",u_blf_x_N,u_blf_y_N,u_blf_z_N,u_cmd_x_N,u_cmd_y_N,u_cmd_z_N,filter_active,"
           "filter_fallback,filter_change_N,filter_min_barrier_m_s";
  }
  out << '\n';
  chunk_.reserve(kChunkNumbers);
  writer_->start();
}

TrajectoryCsv::~TrajectoryCsv() {
  try {
    close();
  } catch (const std::exception&) {  // reported by close() to a caller that asks
  }
}

void TrajectoryCsv::hand_over() {
  writer_->push(chunk_);
  chunk_.reserve(kChunkNumbers);
}

void TrajectoryCsv::close() {
  if (!chunk_.empty()) {
    try {
      hand_over();
    } catch (const std::runtime_error&) {
      writer_->finish();  // ends the thread, and throws the same error
      throw;
    }
  }
  writer_->finish();
}

void write_file_atomically(const std::filesystem::path& file, const std::string& text) {
  const std::filesystem::path tmp = file.string() + ".tmp";
  errno = 0;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    out.close();
    if (!out) {
      const int err = errno != 0 ? errno : EIO;
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw std::runtime_error("cannot write " + file.string() + ": " + std::strerror(err));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw std::runtime_error("cannot write " + file.string() + ": " + ec.message());
}

void TrajectoryCsv::write(const StepRecord& r) {
  const std::size_t start = chunk_.size();
  chunk_.push_back(0.0);  // the row's count, set below
  auto v3 = [&](const Vec3& v) { chunk_.insert(chunk_.end(), {v[0], v[1], v[2]}); };
  const QuadState& x = *r.state;
  chunk_.push_back(r.t_s);
  v3(x.position_m);
  v3(x.velocity_m_s);
  v3(x.euler_rad);
  v3(x.body_rate_rad_s);
  for (int k = 0; k < 4; ++k) chunk_.push_back(r.rotor_speed_rad_s[k]);
  for (const Vec3& p : r.obstacle_position_m) v3(p);
  if (controller_columns_) {
    v3(r.position_terms->e1);
    chunk_.insert(chunk_.end(), {r.fq_hat, r.setpoint->thrust_N, r.setpoint->euler_rad[0],
                                 r.setpoint->euler_rad[1]});
    for (double g : r.position_terms->distance_ratio) chunk_.push_back(g);
  }
  if (filter_columns_) {
    const SafetyFilterResult& f = r.position->filter_result();
    v3(r.position_terms->u_N);
    v3(r.position->command_N());
    // The flags as 1 and 0, which is how %.17g prints 1.0 and 0.0.
    chunk_.insert(chunk_.end(), {f.constrained ? 1.0 : 0.0, f.fallback ? 1.0 : 0.0, f.change_N,
                                 f.min_barrier_m_s < 1e300 ? f.min_barrier_m_s : 0.0});
  }
  chunk_[start] = static_cast<double>(chunk_.size() - start - 1);
  if (chunk_.size() >= kChunkNumbers) hand_over();
}

void print_summary(const RunMetrics& m, double wall_s) {
  std::printf("simulated %.3f s in %.3f s wall (%.0fx real time), %ld plant steps\n", m.duration_s,
              wall_s, wall_s > 0 ? m.duration_s / wall_s : 0.0, m.sim_steps);
  if (m.sim_steps == 0) {  // (the distances are still their "none yet" sentinels)
    std::printf("no plant step was flown: nothing to report\n");
    return;
  }
  std::printf("final |e1| = %.4f m, time to goal = %s, safety violations = %ld\n",
              m.final_position_error_m,
              m.time_to_goal_s ? (std::to_string(*m.time_to_goal_s) + " s").c_str() : "never",
              m.safety_violations);
  std::printf("%4s %8s %10s %10s %7s %8s %10s\n", "obs", "R_i[m]", "min_d[m]", "margin[m]",
              "inside", "exit[s]", "viol_steps");
  for (const auto& o : m.obstacles) {
    std::printf("%4d %8.3f %10.4f %10.4f %7s %8s %10ld\n", o.id, o.safety_radius_m,
                o.min_distance_m, o.min_margin_m, o.started_inside ? "yes" : "no",
                o.exit_time_s ? std::to_string(*o.exit_time_s).substr(0, 6).c_str() : "-",
                o.violation_steps);
  }
  std::printf("max rotor speed = %.1f rad/s (%ld steps at the limit), max tilt = %.2f deg\n",
              m.max_rotor_speed_rad_s, m.rotor_saturation_steps,
              m.max_tilt_rad * 180.0 / 3.14159265358979);
  if (m.diverged)
    std::printf("DIVERGED at t = %.4f s: %s\n", *m.diverged_time_s, m.diverged_reason.c_str());
}

}  // namespace blf
