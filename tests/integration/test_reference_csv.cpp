// Recorded references (--reference FILE.csv) against the contract of
// docs/reference-stream.md: parsing, interpolation, every rejection with its place.
#include "reference_csv.hpp"

#include "temp_dir.hpp"

#include <doctest/doctest.h>

#include <limits>
#include <string>

using cms::app::CsvTrajectory;
using cms::app::load_reference_csv;
using cms::app::RefSample;
using cms::core::Vec6;

namespace {

const std::string kHeader = "t_s,R_m,alpha_rad,z_m,roll_rad,pitch_rad,yaw_rad\n";
const std::string kHeaderRates =
    "t_s,R_m,alpha_rad,z_m,roll_rad,pitch_rad,yaw_rad,dR_m_s,dalpha_rad_s,dz_m_s,droll_rad_s,dpitch_rad_s,dyaw_rad_s\n";

Vec6 v6(double a, double b, double c, double d, double e, double f) {
  Vec6 v;
  v << a, b, c, d, e, f;
  return v;
}

//! Write `text` to a file and load it; the message of a failure, or "" on success.
std::string load_error(const cms::test::TempDir& dir, const std::string& text) {
  const std::string path = dir.write("ref.csv", text);
  auto r = load_reference_csv(path);
  return r ? std::string() : r.error();
}

CsvTrajectory load_ok(const cms::test::TempDir& dir, const std::string& text) {
  const std::string path = dir.write("ref.csv", text);
  auto r = load_reference_csv(path);
  const std::string msg = r ? std::string() : r.error();
  INFO(msg);
  REQUIRE(static_cast<bool>(r));
  return std::move(r).value();
}

void check_near(const Vec6& a, const Vec6& b, double tol = 1e-12) {
  for (int i = 0; i < 6; ++i) CHECK(a(i) == doctest::Approx(b(i)).epsilon(tol));
}

}  // namespace

TEST_CASE("position-only file: interpolation, slope as the rate, holding at both ends") {
  cms::test::TempDir dir("refcsv");
  const CsvTrajectory t = load_ok(dir, kHeader +
                                           "1.0, 1.5, 0.0, 3.0, 0.0, 0.0, 0.0\n"
                                           "2.0, 2.5, 0.2, 3.0, 0.1, -0.1, 0.3\n"
                                           "4.0, 2.5, 0.2, 2.0, 0.1, -0.1, 0.3\n");
  CHECK(t.rows() == 3);
  CHECK(t.first_time_s() == 1.0);
  CHECK(t.last_time_s() == 4.0);
  CHECK_FALSE(t.has_rate_columns());

  // Before the first row: the first row, held (rate 0).
  RefSample s = t.sample(0.0);
  CHECK(s.valid);
  check_near(s.r_d, v6(1.5, 0.0, 3.0, 0.0, 0.0, 0.0));
  check_near(s.rd_dot, Vec6::Zero());
  // On a knot and inside a segment: the interpolant and its slope.
  s = t.sample(1.0);
  check_near(s.r_d, v6(1.5, 0.0, 3.0, 0.0, 0.0, 0.0));
  check_near(s.rd_dot, v6(1.0, 0.2, 0.0, 0.1, -0.1, 0.3));
  s = t.sample(1.25);
  check_near(s.r_d, v6(1.75, 0.05, 3.0, 0.025, -0.025, 0.075));
  check_near(s.rd_dot, v6(1.0, 0.2, 0.0, 0.1, -0.1, 0.3));
  s = t.sample(3.0);
  check_near(s.r_d, v6(2.5, 0.2, 2.5, 0.1, -0.1, 0.3));
  check_near(s.rd_dot, v6(0.0, 0.0, -0.5, 0.0, 0.0, 0.0));
  // The last row and after it: the last row with rate 0.
  for (double tt : {4.0, 4.5, 100.0}) {
    s = t.sample(tt);
    check_near(s.r_d, v6(2.5, 0.2, 2.0, 0.1, -0.1, 0.3));
    check_near(s.rd_dot, Vec6::Zero());
  }
}

TEST_CASE("rate columns are interpolated, not replaced by the slope") {
  cms::test::TempDir dir("refcsv");
  const CsvTrajectory t = load_ok(dir, kHeaderRates +
                                           "0,1,0,3,0,0,0, 0.5,0,0,0,0,0\n"
                                           "1,1,0,3,0,0,0, 1.5,0,0,0,0,-1\n");
  CHECK(t.has_rate_columns());
  RefSample s = t.sample(0.5);
  check_near(s.r_d, v6(1, 0, 3, 0, 0, 0));
  check_near(s.rd_dot, v6(1.0, 0, 0, 0, 0, -0.5));
  s = t.sample(1.0);  // the last row itself still has its given rate
  check_near(s.rd_dot, v6(1.5, 0, 0, 0, 0, -1));
  s = t.sample(1.012);  // after it: held, rate 0
  check_near(s.rd_dot, Vec6::Zero());
  s = t.sample(-0.5);  // before the first row: held, rate 0 (a held pose does not move)
  check_near(s.r_d, v6(1, 0, 3, 0, 0, 0));
  check_near(s.rd_dot, Vec6::Zero());
}

TEST_CASE("tolerated spellings: CRLF, a byte-order mark, blanks, '+', exponents, blank lines at the end") {
  cms::test::TempDir dir("refcsv");
  const CsvTrajectory t = load_ok(dir,
                                  "\xEF\xBB\xBFt_s,R_m,alpha_rad,z_m,roll_rad,pitch_rad,yaw_rad\r\n"
                                  "0,+1.5e0,0,3,0,0,0\r\n"
                                  " 2 ,\t2.5 ,0,3,0,0,1E-1\r\n"
                                  "\r\n\n");
  CHECK(t.rows() == 2);
  check_near(t.sample(1.0).r_d, v6(2.0, 0, 3, 0, 0, 0.05));
}

TEST_CASE("a single row is a constant reference") {
  cms::test::TempDir dir("refcsv");
  const CsvTrajectory t = load_ok(dir, kHeader + "0.5,1.7,0,3.7,0,0,0\n");
  for (double tt : {0.0, 0.5, 9.0}) {
    const RefSample s = t.sample(tt);
    check_near(s.r_d, v6(1.7, 0, 3.7, 0, 0, 0));
    check_near(s.rd_dot, Vec6::Zero());
  }
}

TEST_CASE("every malformed file is rejected with file:line:column and what was expected") {
  cms::test::TempDir dir("refcsv");
  const std::string f = dir.file("ref.csv");
  // Columns are 1-based characters; a missing field is reported just past the line's end.
  struct Case {
    std::string what;
    std::string text;
    std::string where;     // "line:column"
    std::string expected;  // a piece of the message
  };
  const Case cases[] = {
      {"empty file", "", "1:1", "empty file"},
      {"blank file", "\n \n", "1:1", "empty file"},
      {"header only", kHeader, "2:1", "no data rows"},
      {"misspelt header column", "t_s,R_m,alpha,z_m,roll_rad,pitch_rad,yaw_rad\n0,1,0,3,0,0,0\n", "1:9",
       "header column 3 is 'alpha', expected 'alpha_rad'"},
      {"header columns out of order", "t_s,alpha_rad,R_m,z_m,roll_rad,pitch_rad,yaw_rad\n", "1:5", "expected 'R_m'"},
      {"header too short", "t_s,R_m,alpha_rad,z_m,roll_rad,pitch_rad\n", "1:41", "header has 6 columns, expected 7"},
      {"header between 7 and 13", "t_s,R_m,alpha_rad,z_m,roll_rad,pitch_rad,yaw_rad,dR_m_s\n0,1,0,3,0,0,0,0\n", "1:56",
       "header has 8 columns"},
      {"header with an extra column", kHeaderRates.substr(0, kHeaderRates.size() - 1) + ",extra\n", "1:113",
       "header has 14 columns"},
      {"too few fields", kHeader + "0,1,0,3,0,0,0\n1,1,0,3,0,0\n", "3:12", "6 fields, expected 7"},
      {"too many fields", kHeader + "0,1,0,3,0,0,0,9\n", "2:15", "8 fields, expected 7"},
      {"blank line between rows", kHeader + "0,1,0,3,0,0,0\n\n1,1,0,3,0,0,0\n", "3:1", "1 fields, expected 7"},
      {"not a number", kHeader + "0,1,0,3,0,0,0\n1,1,0,abc,0,0,0\n", "3:7",
       "column z_m: 'abc' is not a number, expected a decimal number"},
      {"empty field", kHeader + "0,1,,3,0,0,0\n", "2:5", "column alpha_rad: '' is not a number"},
      {"number with junk", kHeader + "0,1,0,3,0,0,0.5rad\n", "2:13", "column yaw_rad: '0.5rad' is not a number"},
      {"two signs", kHeader + "0,+-1,0,3,0,0,0\n", "2:3", "column R_m"},
      {"infinity", kHeader + "0,1,0,3,inf,0,0\n", "2:9", "column roll_rad: 'inf' is not finite, expected a finite"},
      {"nan", kHeader + "0,1,0,3,0,nan,0\n", "2:11", "column pitch_rad: 'nan' is not finite"},
      {"overflow", kHeader + "0,1e999,0,3,0,0,0\n", "2:3", "column R_m: '1e999' is not finite"},
      {"rate column not finite", kHeaderRates + "0,1,0,3,0,0,0,0,0,0,0,0,-inf\n", "2:25",
       "column dyaw_rad_s: '-inf' is not finite"},
      {"time going back", kHeader + "0,1,0,3,0,0,0\n1,1,0,3,0,0,0\n0.5,1,0,3,0,0,0\n", "4:1",
       "t_s = 0.5 is not greater than the previous row's 1, expected strictly increasing t_s"},
      {"time standing still", kHeader + "0,1,0,3,0,0,0\n  0,1,0,3,0,0,0\n", "3:3", "not greater than"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.what);
    const std::string msg = load_error(dir, c.text);
    CAPTURE(msg);
    CHECK(msg.rfind(f + ":" + c.where + ": ", 0) == 0);
    CHECK(msg.find(c.expected) != std::string::npos);
    CHECK(msg.find('\n') == std::string::npos);  // one line
  }
}

TEST_CASE("a file that cannot be read is named in the message") {
  cms::test::TempDir dir("refcsv");
  const std::string missing = dir.file("does-not-exist.csv");
  auto r = load_reference_csv(missing);
  REQUIRE_FALSE(static_cast<bool>(r));
  CHECK(r.error().rfind(missing + ": cannot open", 0) == 0);
}

TEST_CASE("finite rows at the edge of the double range sample finitely") {
  // Caught by a property of fuzz_reference_csv: rows 2e308 apart overflowed the interpolation.
  cms::test::TempDir dir("refcsv");
  const CsvTrajectory t = load_ok(dir, kHeader +
                                           "0,1e308,0,3,0,0,0\n"
                                           "1,-1e308,0,3,0,0,0\n");
  const RefSample a = t.sample(0.0);
  CHECK(a.r_d(0) == 1e308);
  const RefSample m = t.sample(0.5);
  CHECK(m.r_d(0) == 0.0);  // (1 - a) x + a y, exact here
  CHECK(m.rd_dot(0) == -std::numeric_limits<double>::max());  // the slope overflows: saturated
  // Rows a subnormal time step apart: the slope 1 / 5e-324 is beyond any double.
  const CsvTrajectory s = load_ok(dir, kHeader +
                                           "0,0,0,3,0,0,0\n"
                                           "5e-324,1,0,3,0,0,0\n");
  CHECK(s.sample(0.0).rd_dot(0) == std::numeric_limits<double>::max());
  // Times 2e308 apart: the interval itself overflows, the interpolant does not.
  const CsvTrajectory w = load_ok(dir, kHeader +
                                           "-1e308,0,0,3,0,0,0\n"
                                           "1e308,2,0,3,0,0,0\n");
  CHECK(w.sample(0.0).r_d(0) == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(w.sample(0.0).rd_dot(0) == 0.0);  // 2 over 2e308 s: 0 in doubles
}
