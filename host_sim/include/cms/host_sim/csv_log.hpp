// The --log CSV of cms-host-sim and the event lines it prints: one row per SYNC
// (targets, positions, CiA 402 states per joint) and one per event.
#pragma once

#include "cms/host_sim/sim_robot.hpp"

#include <cstdint>
#include <cstdio>

namespace cms::host_sim {

//! Header of the CSV (one line, no newline): t_s,kind,sync,node,target1_rad..6,q1_rad..6,state1..6,text.
const char* csv_header() noexcept;

//! Writes rows to `csv` (may be null) and echoes events to `echo` (may be null).
//! Times are seconds since `origin_ns` (the power-on). Does not own the files.
class CsvLog final : public SimObserver {
 public:
  CsvLog(std::FILE* csv, std::FILE* echo) noexcept;
  void set_origin(std::int64_t origin_ns) noexcept { origin_ns_ = origin_ns; }
  void on_sync(const SyncRecord& record) noexcept override;
  void on_event(std::int64_t t_ns, std::uint8_t node, const char* text) noexcept override;
  //! Events seen so far (the summary counts them).
  std::uint64_t events() const noexcept { return events_; }

 private:
  double seconds(std::int64_t t_ns) const noexcept;
  std::FILE* csv_;
  std::FILE* echo_;
  std::int64_t origin_ns_ = 0;
  std::uint64_t syncs_ = 0;
  std::uint64_t events_ = 0;
};

}  // namespace cms::host_sim
