// The simulated drive's object dictionary (protocol, "Start-up"): one table of the
// objects, their sizes and access, and the CiA 301 abort code for each wrong access.
#include "cms/host_sim/object_dictionary.hpp"

#include "cms/hal/canopen/protocol.hpp"

#include <cmath>

namespace cms::host_sim {
namespace {

namespace co = hal::canopen;

enum class Access : std::uint8_t { ReadOnly, ReadWrite };

struct Entry {
  std::uint16_t index;
  std::uint8_t sub;
  std::uint8_t size;  //!< bytes
  Access access;
};

// 0x60C2:0 is the record's entry count. 0x6040 and 0x607A are writable so a
// master may also drive the state machine by SDO; the protocol does it by RPDO1.
constexpr Entry kEntries[] = {
    {co::kObjHeartbeatTime, 0, 2, Access::ReadWrite},
    {co::kObjControlword, 0, 2, Access::ReadWrite},
    {co::kObjStatusword, 0, 2, Access::ReadOnly},
    {co::kObjModesOfOperation, 0, 1, Access::ReadWrite},
    {co::kObjModesOfOperationDisplay, 0, 1, Access::ReadOnly},
    {co::kObjPositionActual, 0, 4, Access::ReadOnly},
    {co::kObjTargetPosition, 0, 4, Access::ReadWrite},
    {co::kObjInterpolationPeriod, 0, 1, Access::ReadOnly},
    {co::kObjInterpolationPeriod, 1, 1, Access::ReadWrite},
    {co::kObjInterpolationPeriod, 2, 1, Access::ReadWrite},
};

//! The entry, or the abort code why there is none (no object / no such sub-index).
const Entry* find(std::uint16_t index, std::uint8_t sub, std::uint32_t& abort) noexcept {
  bool index_known = false;
  for (const Entry& e : kEntries) {
    if (e.index != index) continue;
    index_known = true;
    if (e.sub == sub) return &e;
  }
  abort = index_known ? co::kSdoAbortNoSubindex : co::kSdoAbortNoObject;
  return nullptr;
}

std::int8_t as_i8(std::uint32_t v) noexcept { return static_cast<std::int8_t>(static_cast<std::uint8_t>(v & 0xFFU)); }
std::uint32_t from_i8(std::int8_t v) noexcept { return static_cast<std::uint8_t>(v); }

// The exponent range a drive offers for 0x60C2 (1 us .. 1 s steps).
constexpr std::int8_t kIpExponentMin = -6;
constexpr std::int8_t kIpExponentMax = 0;

}  // namespace

std::uint32_t od_read(const OdValues& od, std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                      std::uint8_t& size_bytes) noexcept {
  std::uint32_t abort = 0;
  const Entry* e = find(index, sub, abort);
  if (e == nullptr) return abort;
  size_bytes = e->size;
  switch (index) {
    case co::kObjHeartbeatTime: value = od.heartbeat_ms; break;
    case co::kObjControlword: value = od.controlword; break;
    case co::kObjStatusword: value = od.statusword; break;
    case co::kObjModesOfOperation: value = from_i8(od.mode); break;
    case co::kObjModesOfOperationDisplay: value = from_i8(od.mode_display); break;
    case co::kObjPositionActual: value = static_cast<std::uint32_t>(od.position_counts); break;
    case co::kObjTargetPosition: value = static_cast<std::uint32_t>(od.target_counts); break;
    case co::kObjInterpolationPeriod:
      value = sub == 0 ? 2U : sub == 1 ? od.ip_mantissa : from_i8(od.ip_exponent);
      break;
    default: return co::kSdoAbortNoObject;
  }
  return 0;
}

std::uint32_t od_write(OdValues& od, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                       std::uint8_t size_bytes, OdWrite& changed) noexcept {
  changed = OdWrite::None;
  std::uint32_t abort = 0;
  const Entry* e = find(index, sub, abort);
  if (e == nullptr) return abort;
  if (e->access == Access::ReadOnly) return co::kSdoAbortReadOnly;
  if (size_bytes != 0 && size_bytes > e->size) return kSdoAbortLengthTooHigh;
  if (size_bytes != 0 && size_bytes < e->size) return kSdoAbortLengthTooLow;
  switch (index) {
    case co::kObjHeartbeatTime:
      od.heartbeat_ms = static_cast<std::uint16_t>(value & 0xFFFFU);  // 0 = producer off (CiA 301)
      changed = OdWrite::Heartbeat;
      break;
    case co::kObjControlword:
      od.controlword = static_cast<std::uint16_t>(value & 0xFFFFU);
      changed = OdWrite::Controlword;
      break;
    case co::kObjModesOfOperation:
      // This drive offers cyclic synchronous position only.
      if (as_i8(value) != co::kModeCsp) return co::kSdoAbortValueRange;
      od.mode = co::kModeCsp;
      od.mode_display = co::kModeCsp;
      changed = OdWrite::Mode;
      break;
    case co::kObjTargetPosition:
      od.target_counts = static_cast<std::int32_t>(value);
      changed = OdWrite::Target;
      break;
    case co::kObjInterpolationPeriod:
      if (sub == 1) {
        if ((value & 0xFFU) == 0) return co::kSdoAbortValueRange;  // a period of 0 s
        od.ip_mantissa = static_cast<std::uint8_t>(value & 0xFFU);
      } else {
        const std::int8_t ex = as_i8(value);
        if (ex < kIpExponentMin || ex > kIpExponentMax) return co::kSdoAbortValueRange;
        od.ip_exponent = ex;
      }
      changed = OdWrite::InterpolationPeriod;
      break;
    default: return co::kSdoAbortNoObject;
  }
  return 0;
}

double interpolation_period_s(const OdValues& od) noexcept {
  return static_cast<double>(od.ip_mantissa) * std::pow(10.0, static_cast<double>(od.ip_exponent));
}

}  // namespace cms::host_sim
