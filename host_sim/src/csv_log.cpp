// cms-host-sim's CSV log: fixed columns, numbers with full precision, event texts
// quoted (CSV: a quote inside is doubled), blank fields where a value does not apply.
#include "cms/host_sim/csv_log.hpp"

#include <cmath>

namespace cms::host_sim {
namespace {

void put_quoted(std::FILE* f, const char* text) noexcept {
  std::fputc('"', f);
  for (const char* c = text; *c != '\0'; ++c) {
    if (*c == '"') std::fputc('"', f);
    std::fputc(*c, f);
  }
  std::fputc('"', f);
}

}  // namespace

const char* csv_header() noexcept {
  return "t_s,kind,sync,node,"
         "target1_rad,target2_rad,target3_rad,target4_rad,target5_rad,target6_rad,"
         "q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad,"
         "state1,state2,state3,state4,state5,state6,text";
}

CsvLog::CsvLog(std::FILE* csv, std::FILE* echo) noexcept : csv_(csv), echo_(echo) {
  if (csv_ != nullptr) std::fprintf(csv_, "%s\n", csv_header());
}

double CsvLog::seconds(std::int64_t t_ns) const noexcept { return static_cast<double>(t_ns - origin_ns_) * 1e-9; }

void CsvLog::on_sync(const SyncRecord& r) noexcept {
  ++syncs_;
  if (csv_ == nullptr) return;
  std::fprintf(csv_, "%.6f,sync,%llu,,", seconds(r.t_ns), static_cast<unsigned long long>(r.sync));
  for (int j = 0; j < kNodes; ++j) {
    if (std::isfinite(r.target_rad(j))) std::fprintf(csv_, "%.9f", r.target_rad(j));
    std::fputc(',', csv_);
  }
  for (int j = 0; j < kNodes; ++j) std::fprintf(csv_, "%.9f,", r.q_rad(j));
  for (int j = 0; j < kNodes; ++j) std::fprintf(csv_, "%s,", hal::canopen::to_string(r.state[static_cast<std::size_t>(j)]));
  std::fputc('\n', csv_);
}

void CsvLog::on_event(std::int64_t t_ns, std::uint8_t node, const char* text) noexcept {
  ++events_;
  const double t = seconds(t_ns);
  if (csv_ != nullptr) {
    std::fprintf(csv_, "%.6f,event,%llu,%u,,,,,,,,,,,,,,,,,,,", t, static_cast<unsigned long long>(syncs_),
                 static_cast<unsigned>(node));
    put_quoted(csv_, text);
    std::fputc('\n', csv_);
  }
  if (echo_ != nullptr) std::fprintf(echo_, "cms-host-sim: %.3f s: %s\n", t, text);
}

}  // namespace cms::host_sim
