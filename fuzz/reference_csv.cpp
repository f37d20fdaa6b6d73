// Fuzz target: the CSV reference reader (reference-stream.md, "Recorded trajectory") on any
// text: a rejection carries "name:line:column: reason"; an accepted file samples finitely.
#include "fuzz_support.hpp"

#include "reference_csv.hpp"

#include <cmath>
#include <limits>
#include <string_view>

using namespace cms::app;

namespace {

bool all_finite(const cms::core::Vec6& v) {
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(v(i))) return false;
  }
  return true;
}

void check_sample(const CsvTrajectory& t, double at) {
  const RefSample s = t.sample(at);
  CMS_FUZZ_CHECK(s.valid, "a trajectory sample is always valid");
  CMS_FUZZ_CHECK(all_finite(s.r_d), "r_d sampled from a finite file is finite");
  CMS_FUZZ_CHECK(all_finite(s.rd_dot), "rd_dot sampled from a finite file is finite");
  if (at < t.first_time_s() || at > t.last_time_s()) {
    CMS_FUZZ_CHECK(s.rd_dot.isZero(0.0), "outside the file the reference is held, rate 0");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  constexpr std::string_view kName = "fuzz.csv";
  const Outcome<CsvTrajectory> r = parse_reference_csv(text, kName);
  if (!r) {
    const std::string& e = r.error();
    CMS_FUZZ_CHECK(e.size() > kName.size() + 6, "a rejection has a reason");
    CMS_FUZZ_CHECK(std::string_view(e).substr(0, kName.size() + 1) == "fuzz.csv:", "the reason names the file");
    // "fuzz.csv:LINE:COLUMN: ..." with both numbers >= 1.
    std::size_t p = kName.size() + 1;
    int fields = 0;
    while (fields < 2) {
      const std::size_t q = e.find(':', p);
      CMS_FUZZ_CHECK(q != std::string::npos && q > p, "the reason has a line and a column");
      for (std::size_t i = p; i < q; ++i) CMS_FUZZ_CHECK(e[i] >= '0' && e[i] <= '9', "line/column are numbers");
      CMS_FUZZ_CHECK(!(q == p + 1 && e[p] == '0'), "line/column start at 1");
      p = q + 1;
      ++fields;
    }
    CMS_FUZZ_CHECK(e.size() > p + 1, "the reason says what is wrong");
    return 0;
  }
  const CsvTrajectory& t = r.value();
  CMS_FUZZ_CHECK(t.rows() >= 1, "an accepted file has a data row");
  CMS_FUZZ_CHECK(std::isfinite(t.first_time_s()) && std::isfinite(t.last_time_s()), "times are finite");
  CMS_FUZZ_CHECK(t.rows() == 1 ? t.first_time_s() == t.last_time_s() : t.first_time_s() < t.last_time_s(),
                 "t_s strictly increases");
  const double t0 = t.first_time_s();
  const double t1 = t.last_time_s();
  check_sample(t, t0);
  check_sample(t, t1);
  check_sample(t, std::nextafter(t0, -std::numeric_limits<double>::infinity()));
  check_sample(t, std::nextafter(t1, std::numeric_limits<double>::infinity()));
  check_sample(t, t0 + 0.5 * (t1 - t0));
  check_sample(t, t0 / 2 + t1 / 2);
  // The times the controller would really sample at: every Ts from t_first, for a while.
  const double span = t1 - t0;
  if (std::isfinite(span) && span > 0.0) {
    for (int k = 1; k < 16; ++k) check_sample(t, t0 + span * k / 16.0);
  }
  return 0;
}
