// The options of `cms-ik run`, as parsed from the command line (run_command.cpp)
// and consumed by the session and the reference factory.
#pragma once

#include <optional>
#include <string>

namespace cms::app {

struct RunOptions {
  std::optional<std::string> drive;      //!< required: "sim" or "can"
  std::optional<std::string> iface;      //!< --iface: the SocketCAN interface of --drive can
  std::optional<std::string> config_file;  //!< --config FILE.json; none: the built-in configuration
  std::optional<std::string> scenario;   //!< none given and no other source: the default scenario
  std::optional<std::string> reference;  //!< --reference FILE.csv
  std::optional<std::string> udp;        //!< --udp [ADDR:]PORT: the live stream (reference-stream.md)
  std::optional<double> duration_s;      //!< none: the source's default (a scenario's, a file's end + tail)
  std::optional<double> delay_s;         //!< SimDrive plant delay; none: AppConfig's
  std::optional<double> predictor_delay_s;  //!< the predictor's d^; none: --delay if given, else AppConfig's
  std::string log_file = "cms-ik-run-log.csv";
  std::string summary_file = "cms-ik-run-summary.json";
  bool realtime = false;
  bool realtime_required = false;        //!< implies realtime
  std::optional<int> priority;           //!< SCHED_FIFO priority; none: AppConfig's
  std::optional<int> cpu;                //!< pin the loop thread; none: AppConfig's (no pinning)
  std::optional<int> max_overruns;       //!< consecutive overruns that stop the run; none: AppConfig's
  bool compensation = true;
  bool quiet = false;
  bool help = false;
};

}  // namespace cms::app
