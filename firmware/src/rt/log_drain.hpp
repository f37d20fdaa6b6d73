// The consumer side of the loop's log ring: writes the CSV rows (contract columns,
// then the timing/drive extras) and folds every cycle into the run summary.
#pragma once

#include "rt/cycle_record.hpp"
#include "run_log.hpp"
#include "run_summary.hpp"

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

namespace cms::app {

//! The columns cms-ik run appends after the simulator's (which end with status, lock_passes).
std::vector<std::string> rt_log_columns();

//! Median, p99 (nearest rank) and max of a sample; zeros when empty.
ComputeStats sample_stats(std::vector<double> values);

//! Not thread-safe: one consumer thread, or the test's own thread after the loop.
class LogDrain {
 public:
  //! `log` may be null (summary only).
  LogDrain(const core::RobotModel& robot, double Ts_s, std::size_t expected_cycles, RunLogWriter* log);

  void consume(const CycleRecord& rec);
  //! Pops and consumes everything currently in the ring; returns how many.
  std::size_t drain(LogRing& ring);

  //! See SummaryAccumulator::set_measurement_resolution.
  void set_measurement_resolution(double rad) noexcept { acc_.set_measurement_resolution(rad); }
  std::uint64_t records() const noexcept { return records_; }
  RunFigures figures() const { return acc_.finish(); }
  ComputeStats wake_latency_us() const { return sample_stats(wake_us_); }

 private:
  SummaryAccumulator acc_;
  RunLogWriter* log_;
  std::vector<double> wake_us_;
  std::string extra_;  //!< reused row buffer for the extra columns
  std::uint64_t records_ = 0;
};

//! Runs LogDrain::drain on its own (non-real-time) thread until stopped. Polls:
//! the loop never signals it, so the cycle stays free of syscalls for logging.
class LogWriterThread {
 public:
  //! `loop_cpu`: the CPU the loop is pinned to (-1 = none); the writer leaves it.
  LogWriterThread(LogRing& ring, LogDrain& drain, int loop_cpu);
  ~LogWriterThread();
  LogWriterThread(const LogWriterThread&) = delete;
  LogWriterThread& operator=(const LogWriterThread&) = delete;

  void start();
  //! After the producer has finished: drains what is left, then joins.
  void stop_and_join();

 private:
  void body();

  LogRing& ring_;
  LogDrain& drain_;
  int loop_cpu_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace cms::app
