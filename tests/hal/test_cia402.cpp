// Unit tests of the CiA 402 power state machine: the statusword table, the master's
// controlword sequence, and the drive-side transitions (protocol, "Start-up").
#include "cms/hal/canopen/cia402.hpp"

#include <doctest/doctest.h>

#include <string>

using namespace cms::hal::canopen;
using S = Cia402State;

TEST_CASE("statusword table: mask 0x4F / 0x6F, other bits ignored") {
  struct Row {
    std::uint16_t sw;
    S state;
  };
  const Row rows[] = {
      {0x0000, S::NotReadyToSwitchOn}, {0x0040, S::SwitchOnDisabled}, {0x0021, S::ReadyToSwitchOn},
      {0x0023, S::SwitchedOn},         {0x0027, S::OperationEnabled}, {0x0007, S::QuickStopActive},
      {0x000F, S::FaultReactionActive}, {0x0008, S::Fault},
      // Bit 4 (voltage enabled), bit 7 (warning), bits 8+ (remote, target reached,
      // mode specific) do not change the state.
      {0x0010, S::NotReadyToSwitchOn}, {0x0050, S::SwitchOnDisabled}, {0x0060, S::SwitchOnDisabled},
      {0x0031, S::ReadyToSwitchOn},    {0x0233, S::SwitchedOn},       {0x1637, S::OperationEnabled},
      {0x00B7, S::OperationEnabled},   {0x0017, S::QuickStopActive},  {0x001F, S::FaultReactionActive},
      {0x0028, S::Fault},              {0x0218, S::Fault},            {0x0088, S::Fault},
      // Patterns of no row.
      {0x0001, S::Unknown},            {0x0041, S::Unknown},          {0x0067, S::Unknown},
      {0x0025, S::Unknown},            {0x004F, S::Unknown},
  };
  for (const Row& r : rows) {
    CAPTURE(r.sw);
    CHECK(decode_statusword(r.sw) == r.state);
  }
}

TEST_CASE("encode_statusword round-trips and reports the document's masked values") {
  const S all[] = {S::NotReadyToSwitchOn, S::SwitchOnDisabled, S::ReadyToSwitchOn, S::SwitchedOn,
                   S::OperationEnabled,   S::QuickStopActive,  S::FaultReactionActive, S::Fault, S::Unknown};
  for (S s : all) CHECK(decode_statusword(encode_statusword(s)) == s);
  // The document's values under mask 0x006F.
  CHECK((encode_statusword(S::ReadyToSwitchOn) & kSwStateMask) == 0x0021);
  CHECK((encode_statusword(S::SwitchedOn) & kSwStateMask) == 0x0023);
  CHECK((encode_statusword(S::OperationEnabled) & kSwStateMask) == 0x0027);
  CHECK((encode_statusword(S::Fault) & kSwStateMask) == 0x0008);
  CHECK((encode_statusword(S::QuickStopActive) & kSwStateMask) == 0x0007);
  // Voltage enabled where the power stage is on.
  CHECK((encode_statusword(S::OperationEnabled) & 0x0010) != 0);
  CHECK((encode_statusword(S::SwitchOnDisabled) & 0x0010) == 0);
  CHECK(std::string(to_string(S::OperationEnabled)) == "operation enabled");
  CHECK(std::string(to_string(S::Fault)) == "fault");
  CHECK(std::string(to_string(S::SwitchOnDisabled)) == "switch on disabled");
}

TEST_CASE("master: controlword toward operation enabled is 0x0006 -> 0x0007 -> 0x000F") {
  CHECK(controlword_toward_enabled(S::SwitchOnDisabled) == 0x0006);
  CHECK(controlword_toward_enabled(S::ReadyToSwitchOn) == 0x0007);
  CHECK(controlword_toward_enabled(S::SwitchedOn) == 0x000F);
  CHECK(controlword_toward_enabled(S::OperationEnabled) == 0x000F);
  CHECK(controlword_toward_enabled(S::QuickStopActive) == 0x0000);
  CHECK(controlword_toward_enabled(S::Fault) == 0);
  CHECK(controlword_toward_enabled(S::NotReadyToSwitchOn) == 0);

  // Driving a drive with it reaches operation enabled in three steps.
  Cia402Machine m;
  m.boot();
  int steps = 0;
  while (!m.operation_enabled() && steps < 10) {
    m.on_controlword(controlword_toward_enabled(decode_statusword(m.statusword())));
    ++steps;
  }
  CHECK(m.operation_enabled());
  CHECK(steps == 3);
}

TEST_CASE("drive: transitions of the CiA 402 state machine") {
  // Each row: start state reached by a path, then one controlword, expected state.
  struct Row {
    const char* what;
    std::initializer_list<std::uint16_t> path;
    std::uint16_t cw;
    S expect;
  };
  const Row rows[] = {
      {"2 shutdown", {}, 0x0006, S::ReadyToSwitchOn},
      {"switch on disabled ignores switch on", {}, 0x0007, S::SwitchOnDisabled},
      {"switch on disabled ignores enable", {}, 0x000F, S::SwitchOnDisabled},
      {"3 switch on", {0x0006}, 0x0007, S::SwitchedOn},
      {"3 switch on with bit 3 set", {0x0006}, 0x000F, S::SwitchedOn},
      {"7 disable voltage", {0x0006}, 0x0000, S::SwitchOnDisabled},
      {"7 quick stop", {0x0006}, 0x0002, S::SwitchOnDisabled},
      {"4 enable operation", {0x0006, 0x0007}, 0x000F, S::OperationEnabled},
      {"6 shutdown", {0x0006, 0x0007}, 0x0006, S::ReadyToSwitchOn},
      {"10 disable voltage", {0x0006, 0x0007}, 0x0000, S::SwitchOnDisabled},
      {"10 quick stop", {0x0006, 0x0007}, 0x0002, S::SwitchOnDisabled},
      {"5 disable operation", {0x0006, 0x0007, 0x000F}, 0x0007, S::SwitchedOn},
      {"8 shutdown", {0x0006, 0x0007, 0x000F}, 0x0006, S::ReadyToSwitchOn},
      {"9 disable voltage", {0x0006, 0x0007, 0x000F}, 0x0000, S::SwitchOnDisabled},
      {"11 quick stop", {0x0006, 0x0007, 0x000F}, 0x0002, S::QuickStopActive},
      {"enabled stays on 0x000F", {0x0006, 0x0007, 0x000F}, 0x000F, S::OperationEnabled},
      {"12 quick stop active -> disable voltage", {0x0006, 0x0007, 0x000F, 0x0002}, 0x0000, S::SwitchOnDisabled},
      {"quick stop active holds on enable (no 16)", {0x0006, 0x0007, 0x000F, 0x0002}, 0x000F, S::QuickStopActive},
      {"bit 7 outside fault changes nothing", {0x0006, 0x0007, 0x000F}, 0x008F, S::OperationEnabled},
  };
  for (const Row& r : rows) {
    CAPTURE(r.what);
    Cia402Machine m;
    m.boot();
    for (std::uint16_t cw : r.path) m.on_controlword(cw);
    CHECK(m.on_controlword(r.cw) == r.expect);
    CHECK(decode_statusword(m.statusword()) == r.expect);
  }
}

TEST_CASE("drive: not ready until boot, fault until a rising edge of bit 7") {
  Cia402Machine m;
  CHECK(m.state() == S::NotReadyToSwitchOn);
  CHECK(m.on_controlword(0x0006) == S::NotReadyToSwitchOn);
  m.boot();
  CHECK(m.state() == S::SwitchOnDisabled);
  m.on_controlword(0x0006);
  m.on_controlword(0x0007);
  m.on_controlword(0x000F);
  REQUIRE(m.operation_enabled());
  m.raise_fault();
  CHECK(decode_statusword(m.statusword()) == S::Fault);
  CHECK(m.on_controlword(0x000F) == S::Fault);  // no command leaves Fault but the reset
  CHECK(m.on_controlword(0x0006) == S::Fault);
  CHECK(m.on_controlword(0x0080) == S::SwitchOnDisabled);  // 15: rising edge

  // Bit 7 held high is no edge: a drive that faults again stays in Fault.
  m.raise_fault();
  CHECK(m.on_controlword(0x0080) == S::Fault);
  CHECK(m.on_controlword(0x0000) == S::Fault);
  CHECK(m.on_controlword(0x0080) == S::SwitchOnDisabled);
  // The master's sequence from there.
  CHECK(m.on_controlword(0x0006) == S::ReadyToSwitchOn);
}
