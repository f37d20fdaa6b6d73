// The cms-host-sim executable from outside: --help exits 0 and tells the options, bad
// options exit 2 with a message, an interface that cannot be opened exits 1.
#include <doctest/doctest.h>

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace {

struct Run {
  int code = -1;
  std::string out;  //!< stdout and stderr
};

Run run(const std::string& args) {
  const std::string cmd = std::string(CMS_HOST_SIM_EXE) + " " + args + " 2>&1";
  Run r;
  std::FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr) r.out += buf;
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace

TEST_CASE("cms-host-sim --help exits 0 and names the usage") {
  const Run r = run("--help");
  CHECK(r.code == 0);
  CHECK(r.out.find("usage: cms-host-sim --iface IFACE [options]") != std::string::npos);
  CHECK(r.out.find("--exit-after-idle S") != std::string::npos);
}

TEST_CASE("cms-host-sim: bad options exit 2 with the reason") {
  Run r = run("--iface vcan0 --drop-tpdo 2");
  CHECK(r.code == 2);
  CHECK(r.out == "cms-host-sim: --drop-tpdo: '2': expected a fraction in [0, 1] (see cms-host-sim --help)\n");
  r = run("");
  CHECK(r.code == 2);
  CHECK(r.out.find("--iface IFACE is required") != std::string::npos);
  r = run("--iface vcan0 --frobnicate");
  CHECK(r.code == 2);
  CHECK(r.out.find("unknown option '--frobnicate'") != std::string::npos);
}

TEST_CASE("cms-host-sim: an interface that cannot be opened exits 1 and says why") {
  const Run r = run("--iface cmsnosuch9 --quiet");
  CHECK(r.code == 1);
  CHECK(r.out.rfind("cms-host-sim: ", 0) == 0);
  CHECK(r.out.find("summary") == std::string::npos);  // it never ran
  CHECK(r.out.find("--drive") == std::string::npos);   // cms-ik's option, not ours
}
