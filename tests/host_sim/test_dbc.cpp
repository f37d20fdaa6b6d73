// docs/cms-ik.dbc against the protocol: every line is DBC syntax, the messages are exactly
// the protocol's COB-IDs and lengths, signals fit, and decoding real frames gives the fields.
#include "cms/hal/canopen/cia402.hpp"
#include "cms/hal/canopen/protocol.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace co = cms::hal::canopen;

namespace {

struct Signal {
  std::string name;
  int start = 0;
  int length = 0;
  bool little_endian = true;
  bool is_signed = false;
  double factor = 1.0;
  double offset = 0.0;
  std::string unit;
  std::vector<std::string> receivers;
};

struct Message {
  std::uint32_t id = 0;
  std::string name;
  int dlc = 0;
  std::string sender;
  std::vector<Signal> signals;
};

struct Dbc {
  std::set<std::string> nodes;
  std::map<std::uint32_t, Message> messages;
  std::map<std::pair<std::uint32_t, std::string>, std::map<std::int64_t, std::string>> values;
  std::vector<std::string> errors;
};

std::vector<std::string> split_list(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string part;
  while (std::getline(in, part, sep)) {
    if (!part.empty()) out.push_back(part);
  }
  return out;
}

Dbc load(const std::string& path) {
  Dbc d;
  std::ifstream in(path);
  REQUIRE_MESSAGE(in.good(), "cannot read " << path);
  const std::regex bo(R"re(^BO_ (\d+) ([A-Za-z_][A-Za-z0-9_]*): (\d) ([A-Za-z_][A-Za-z0-9_]*)$)re");
  const std::regex sg(
      R"re(^ SG_ ([A-Za-z_][A-Za-z0-9_]*) : (\d+)\|(\d+)@([01])([+-]) \(([-0-9.Ee+]+),([-0-9.Ee+]+)\) )re"
      R"re(\[([-0-9.Ee+]+)\|([-0-9.Ee+]+)\] "([^"]*)" ([A-Za-z_][A-Za-z0-9_,]*)$)re");
  const std::regex val(R"re(^VAL_ (\d+) ([A-Za-z_][A-Za-z0-9_]*)((?: -?\d+ "[^"]*")+) ;$)re");
  const std::regex val_table(R"re(^VAL_TABLE_ ([A-Za-z_][A-Za-z0-9_]*)((?: -?\d+ "[^"]*")+) ;$)re");
  const std::regex cm(R"re(^CM_ (?:(?:BU_ [A-Za-z_0-9]+ |BO_ \d+ |SG_ \d+ [A-Za-z_0-9]+ )?)"[^";]*";$)re");
  const std::regex ba(R"re(^BA_(?:DEF_|DEF_DEF_)? .*;$)re");
  const std::regex pair(R"re((-?\d+) "([^"]*)")re");
  std::string line;
  Message* current = nullptr;
  int n = 0;
  bool in_ns = false;
  while (std::getline(in, line)) {
    ++n;
    std::smatch m;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (in_ns && !line.empty() && line[0] == '\t') continue;
    in_ns = false;
    if (line.empty()) {
      current = nullptr;
    } else if (line.starts_with("VERSION \"") || line == "BS_:") {
    } else if (line == "NS_ :") {
      in_ns = true;
    } else if (line.starts_with("BU_: ")) {
      for (const auto& node : split_list(line.substr(5), ' ')) d.nodes.insert(node);
    } else if (std::regex_match(line, m, bo)) {
      Message msg;
      msg.id = static_cast<std::uint32_t>(std::stoul(m[1]));
      msg.name = m[2];
      msg.dlc = std::stoi(m[3]);
      msg.sender = m[4];
      if (d.messages.count(msg.id) != 0) d.errors.push_back("line " + std::to_string(n) + ": duplicate BO_ id");
      current = &(d.messages[msg.id] = msg);
    } else if (std::regex_match(line, m, sg)) {
      if (current == nullptr) {
        d.errors.push_back("line " + std::to_string(n) + ": SG_ outside a BO_");
        continue;
      }
      Signal s;
      s.name = m[1];
      s.start = std::stoi(m[2]);
      s.length = std::stoi(m[3]);
      s.little_endian = m[4] == "1";
      s.is_signed = m[5] == "-";
      s.factor = std::stod(m[6]);
      s.offset = std::stod(m[7]);
      s.unit = m[10];
      s.receivers = split_list(m[11], ',');
      current->signals.push_back(s);
    } else if (std::regex_match(line, m, val)) {
      auto& table = d.values[{static_cast<std::uint32_t>(std::stoul(m[1])), m[2]}];
      const std::string pairs = m[3];
      for (std::sregex_iterator it(pairs.begin(), pairs.end(), pair), end; it != end; ++it) {
        table[std::stoll((*it)[1])] = (*it)[2];
      }
    } else if (std::regex_match(line, val_table) || std::regex_match(line, cm) || std::regex_match(line, ba)) {
    } else {
      d.errors.push_back("line " + std::to_string(n) + ": not DBC syntax: " + line);
    }
  }
  return d;
}

const Dbc& dbc() {
  static const Dbc d = load(std::string(CMS_SOURCE_DIR) + "/docs/cms-ik.dbc");
  return d;
}

//! Raw value of a little-endian (Intel) signal, sign-extended if signed.
std::int64_t raw_value(const Signal& s, const cms::hal::CanFrame& f) {
  std::uint64_t bits = 0;
  for (int i = 0; i < 8; ++i) bits |= static_cast<std::uint64_t>(f.data[static_cast<std::size_t>(i)]) << (8 * i);
  std::uint64_t v = (bits >> s.start) & (s.length == 64 ? ~0ULL : ((1ULL << s.length) - 1));
  if (s.is_signed && ((v >> (s.length - 1)) & 1U) != 0U) v |= ~((1ULL << s.length) - 1);
  return static_cast<std::int64_t>(v);
}

const Signal& signal(std::uint32_t id, const std::string& name) {
  const auto it = dbc().messages.find(id);
  REQUIRE(it != dbc().messages.end());
  for (const Signal& s : it->second.signals) {
    if (s.name == name) return s;
  }
  FAIL("no signal " << name << " in message " << id);
  static Signal none;
  return none;
}

}  // namespace

TEST_CASE("cms-ik.dbc: every line is DBC syntax") {
  for (const auto& e : dbc().errors) FAIL_CHECK(e);
  CHECK(dbc().errors.empty());
  CHECK(dbc().nodes == std::set<std::string>{"Controller", "Drive_1", "Drive_2", "Drive_3", "Drive_4", "Drive_5", "Drive_6"});
}

TEST_CASE("cms-ik.dbc: exactly the protocol's frames, with their lengths and senders") {
  std::map<std::uint32_t, int> expect{{co::kCobNmt, 2}, {co::kCobSync, 0},
                                      {co::kCobHeartbeat + co::kControllerNodeId, 1}};
  for (std::uint32_t n = 1; n <= 6; ++n) {
    expect[co::kCobEmcy + n] = 8;
    expect[co::kCobTpdo1 + n] = 6;
    expect[co::kCobRpdo1 + n] = 6;
    expect[co::kCobSdoTx + n] = 8;
    expect[co::kCobSdoRx + n] = 8;
    expect[co::kCobHeartbeat + n] = 1;
  }
  std::map<std::uint32_t, int> got;
  for (const auto& [id, m] : dbc().messages) got[id] = m.dlc;
  CHECK(got == expect);
  for (const auto& entry : dbc().messages) {
    const std::uint32_t id = entry.first;
    const auto& m = entry.second;
    CAPTURE(m.name);
    CHECK(dbc().nodes.count(m.sender) == 1);
    const co::Classified c = co::classify(id);
    const bool from_drive = c.kind == co::FrameKind::Emcy || c.kind == co::FrameKind::Tpdo1 ||
                            c.kind == co::FrameKind::SdoResponse ||
                            (c.kind == co::FrameKind::Heartbeat && c.node != co::kControllerNodeId);
    CHECK(m.sender == (from_drive ? "Drive_" + std::to_string(c.node) : std::string("Controller")));
  }
}

TEST_CASE("cms-ik.dbc: signals are little endian, inside the DLC, without overlap") {
  for (const auto& entry : dbc().messages) {
    const auto& m = entry.second;
    std::uint64_t used = 0;
    std::set<std::string> names;
    for (const Signal& s : m.signals) {
      CAPTURE(m.name);
      CAPTURE(s.name);
      CHECK(s.little_endian);
      CHECK(s.length >= 1);
      CHECK(s.start + s.length <= 8 * m.dlc);
      CHECK(names.insert(s.name).second);
      const std::uint64_t mask = (s.length == 64 ? ~0ULL : ((1ULL << s.length) - 1)) << s.start;
      CHECK((used & mask) == 0U);
      used |= mask;
      for (const auto& r : s.receivers) CHECK(dbc().nodes.count(r) == 1);
    }
    // Every payload byte is described (SYNC has none).
    CHECK(used == (m.dlc == 8 ? ~0ULL : ((1ULL << (8 * m.dlc)) - 1)));
  }
  for (const auto& entry : dbc().values) {
    const auto& key = entry.first;
    CAPTURE(key.second);
    const auto it = dbc().messages.find(key.first);
    REQUIRE(it != dbc().messages.end());
    bool found = false;
    for (const Signal& s : it->second.signals) found = found || s.name == key.second;
    CHECK(found);
  }
}

TEST_CASE("cms-ik.dbc: decoding the protocol's frames gives their fields (default units)") {
  using cms::hal::CanFrame;
  const CanFrame tp = co::encode_tpdo1(2, 0x0037, -1570796);
  CHECK(raw_value(signal(0x182, "Statusword"), tp) == 0x0037);
  const Signal& pos = signal(0x182, "PositionActual");
  CHECK(raw_value(pos, tp) == -1570796);
  CHECK(static_cast<double>(raw_value(pos, tp)) * pos.factor + pos.offset == doctest::Approx(-1.570796));
  CHECK(pos.unit == "rad");
  const CanFrame rp = co::encode_rpdo1(6, 0x000F, 123456789);
  CHECK(raw_value(signal(0x206, "Controlword"), rp) == 0x000F);
  CHECK(raw_value(signal(0x206, "TargetPosition"), rp) == 123456789);
  CHECK(signal(0x206, "TargetPosition").factor == 1e-6);
  const CanFrame em = co::encode_emcy(3, co::kEmcyPositionLimit, 0x21);
  CHECK(raw_value(signal(0x083, "ErrorCode"), em) == co::kEmcyPositionLimit);
  CHECK(raw_value(signal(0x083, "ErrorRegister"), em) == 0x21);
  const CanFrame nmt = co::encode_nmt(co::NmtCommand::ResetCommunication, 4);
  CHECK(raw_value(signal(0x000, "Command"), nmt) == 0x82);
  CHECK(raw_value(signal(0x000, "NodeId"), nmt) == 4);
  const CanFrame sdo = co::encode_sdo_download(1, 0x60C2, 2, 0xFD, 1);
  CHECK(raw_value(signal(0x601, "Command"), sdo) == 0x2F);
  CHECK(raw_value(signal(0x601, "Index"), sdo) == 0x60C2);
  CHECK(raw_value(signal(0x601, "SubIndex"), sdo) == 2);
  CHECK(raw_value(signal(0x601, "Data"), sdo) == 0xFD);
  const CanFrame hb = co::encode_heartbeat(5, co::NmtState::Operational);
  CHECK(raw_value(signal(0x705, "NmtState"), hb) == 5);
}

TEST_CASE("cms-ik.dbc: value tables name the protocol's NMT states, controlwords and statuswords") {
  const auto& v = dbc().values;
  for (std::uint32_t n = 1; n <= 6; ++n) {
    CAPTURE(n);
    const auto& sw = v.at({0x180 + n, "Statusword"});
    using S = co::Cia402State;
    for (const S s : {S::NotReadyToSwitchOn, S::SwitchOnDisabled, S::ReadyToSwitchOn, S::SwitchedOn,
                      S::OperationEnabled, S::QuickStopActive, S::FaultReactionActive, S::Fault}) {
      const auto it = sw.find(co::encode_statusword(s));
      REQUIRE_MESSAGE(it != sw.end(), "no name for statusword 0x" << std::hex << co::encode_statusword(s));
      std::string want = co::to_string(s);
      for (char& c : want) c = c == ' ' ? '_' : c;
      CHECK(it->second == want);
    }
    const auto& cw = v.at({0x200 + n, "Controlword"});
    for (const std::uint16_t w : {co::kCwShutdown, co::kCwSwitchOn, co::kCwEnableOperation, co::kCwQuickStop,
                                  co::kCwDisableVoltage, co::kCwFaultReset}) {
      CHECK(cw.count(w) == 1);
    }
    const auto& hb = v.at({0x700 + n, "NmtState"});
    CHECK(hb.at(0x00) == "boot_up");
    CHECK(hb.at(0x04) == "stopped");
    CHECK(hb.at(0x05) == "operational");
    CHECK(hb.at(0x7F) == "pre_operational");
    const auto& em = v.at({0x080 + n, "ErrorCode"});
    for (const std::uint16_t c : {co::kEmcyNoError, co::kEmcyPositionLimit, co::kEmcyVelocityLimit,
                                  co::kEmcySyncWatchdog, co::kEmcyInjected}) {
      CHECK(em.count(c) == 1);
    }
  }
  const auto& nmt = v.at({0x000, "Command"});
  CHECK(nmt.at(0x01) == "start");
  CHECK(nmt.at(0x02) == "stop");
  CHECK(nmt.at(0x80) == "enter_pre_operational");
  CHECK(nmt.at(0x81) == "reset_node");
  CHECK(nmt.at(0x82) == "reset_communication");
}
