// CANopen (CiA 301) frames of the drive bus, exactly as docs/can-protocol.md
// specifies them: COB-IDs, pure encoders and decoders, no state, no I/O.
#pragma once

#include "cms/hal/can/can_frame.hpp"

#include <array>
#include <cstdint>

namespace cms::hal::canopen {

// COB-ID function codes (node-ID added where the protocol says "+n").
inline constexpr std::uint32_t kCobNmt = 0x000;
inline constexpr std::uint32_t kCobSync = 0x080;
inline constexpr std::uint32_t kCobEmcy = 0x080;  //!< + node (1..127)
inline constexpr std::uint32_t kCobTpdo1 = 0x180;
inline constexpr std::uint32_t kCobRpdo1 = 0x200;
inline constexpr std::uint32_t kCobSdoTx = 0x580;  //!< drive -> controller (response)
inline constexpr std::uint32_t kCobSdoRx = 0x600;  //!< controller -> drive (request)
inline constexpr std::uint32_t kCobHeartbeat = 0x700;

inline constexpr std::uint8_t kControllerNodeId = 0x7F;

enum class NmtCommand : std::uint8_t {
  Start = 0x01,
  Stop = 0x02,
  PreOperational = 0x80,
  ResetNode = 0x81,
  ResetCommunication = 0x82,
};

//! NMT state as a heartbeat carries it.
enum class NmtState : std::uint8_t {
  BootUp = 0x00,
  Stopped = 0x04,
  Operational = 0x05,
  PreOperational = 0x7F,
};

// Object dictionary entries the protocol uses.
inline constexpr std::uint16_t kObjHeartbeatTime = 0x1017;   //!< u16 ms
inline constexpr std::uint16_t kObjControlword = 0x6040;
inline constexpr std::uint16_t kObjStatusword = 0x6041;
inline constexpr std::uint16_t kObjModesOfOperation = 0x6060;         //!< i8, 8 = CSP
inline constexpr std::uint16_t kObjModesOfOperationDisplay = 0x6061;  //!< i8
inline constexpr std::uint16_t kObjPositionActual = 0x6064;           //!< i32 counts
inline constexpr std::uint16_t kObjTargetPosition = 0x607A;           //!< i32 counts
inline constexpr std::uint16_t kObjInterpolationPeriod = 0x60C2;      //!< sub1 u8 mantissa, sub2 i8 exponent
inline constexpr std::int8_t kModeCsp = 8;

//! Which protocol frame a COB-ID is, and from/for which node.
enum class FrameKind : std::uint8_t {
  Unknown, Nmt, Sync, Emcy, Tpdo1, Rpdo1, SdoResponse, SdoRequest, Heartbeat,
};
struct Classified {
  FrameKind kind = FrameKind::Unknown;
  std::uint8_t node = 0;  //!< 1..127 for node-specific frames, 0 otherwise
};
//! By COB-ID alone (lengths are checked by the decoders).
Classified classify(std::uint32_t cob_id) noexcept;

// --- cyclic frames -----------------------------------------------------------
CanFrame encode_nmt(NmtCommand cmd, std::uint8_t node /* 0 = all */) noexcept;
CanFrame encode_sync() noexcept;
CanFrame encode_heartbeat(std::uint8_t node, NmtState state) noexcept;
CanFrame encode_rpdo1(std::uint8_t node, std::uint16_t controlword, std::int32_t target_counts) noexcept;
CanFrame encode_tpdo1(std::uint8_t node, std::uint16_t statusword, std::int32_t position_counts) noexcept;
CanFrame encode_emcy(std::uint8_t node, std::uint16_t error_code, std::uint8_t error_register) noexcept;

struct NmtFrame {
  NmtCommand command{};
  std::uint8_t node = 0;
};
struct Pdo1 {  //!< RPDO1 and TPDO1 have the same layout: [word u16][position i32]
  std::uint8_t node = 0;
  std::uint16_t word = 0;          //!< controlword (RPDO1) or statusword (TPDO1)
  std::int32_t position_counts = 0;  //!< target (RPDO1) or actual (TPDO1)
};
struct Emcy {
  std::uint8_t node = 0;
  std::uint16_t error_code = 0;  //!< 0x0000 = error reset / no error
  std::uint8_t error_register = 0;
  std::array<std::uint8_t, 5> vendor{};
};
struct Heartbeat {
  std::uint8_t node = 0;
  NmtState state{};
};

// Decoders: false (output untouched) if the frame is not that frame with the
// protocol's exact length, or carries an undefined command/state.
bool decode_nmt(const CanFrame& f, NmtFrame& out) noexcept;
bool decode_rpdo1(const CanFrame& f, Pdo1& out) noexcept;
bool decode_tpdo1(const CanFrame& f, Pdo1& out) noexcept;
bool decode_emcy(const CanFrame& f, Emcy& out) noexcept;
bool decode_heartbeat(const CanFrame& f, Heartbeat& out) noexcept;
bool is_sync(const CanFrame& f) noexcept;

// --- expedited SDO (CiA 301 7.2.4.3) -----------------------------------------
//! Client -> server requests.
CanFrame encode_sdo_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                             std::uint8_t size_bytes /* 1, 2 or 4 */) noexcept;
CanFrame encode_sdo_upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub) noexcept;

struct SdoRequest {
  std::uint8_t node = 0;
  bool download = false;     //!< true: write (value, size valid); false: read
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint32_t value = 0;
  std::uint8_t size_bytes = 0;  //!< 1..4; 0 = size not indicated
};
bool decode_sdo_request(const CanFrame& f, SdoRequest& out) noexcept;

//! Server -> client responses.
CanFrame encode_sdo_download_ack(std::uint8_t node, std::uint16_t index, std::uint8_t sub) noexcept;
CanFrame encode_sdo_upload_reply(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                 std::uint8_t size_bytes) noexcept;
CanFrame encode_sdo_abort(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint32_t abort_code) noexcept;

struct SdoResponse {
  enum class Kind : std::uint8_t { DownloadAck, UploadReply, Abort } kind = Kind::Abort;
  std::uint8_t node = 0;
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint32_t value = 0;       //!< UploadReply: the value; Abort: the abort code
  std::uint8_t size_bytes = 0;   //!< UploadReply: 1..4 (0 = not indicated)
};
bool decode_sdo_response(const CanFrame& f, SdoResponse& out) noexcept;

//! CiA 301 abort codes the drives use, with their text ("object does not exist
//! in the object dictionary", ...); "unknown abort code" otherwise.
inline constexpr std::uint32_t kSdoAbortTimeout = 0x05040000;
inline constexpr std::uint32_t kSdoAbortUnknownCommand = 0x05040001;
inline constexpr std::uint32_t kSdoAbortReadOnly = 0x06010002;
inline constexpr std::uint32_t kSdoAbortNoObject = 0x06020000;
inline constexpr std::uint32_t kSdoAbortNoSubindex = 0x06090011;
inline constexpr std::uint32_t kSdoAbortValueRange = 0x06090030;
inline constexpr std::uint32_t kSdoAbortGeneral = 0x08000000;
const char* sdo_abort_text(std::uint32_t abort_code) noexcept;

// EMCY error codes the simulated drives raise (protocol, "What the simulated drive
// does"). CiA 402 names the two protection codes; CiA 301 has no code for a missing
// SYNC, and a drive without SYNC latches no RPDO, which CiA 301 calls "RPDO timeout".
inline constexpr std::uint16_t kEmcyNoError = 0x0000;        //!< error reset / no error
inline constexpr std::uint16_t kEmcyGeneric = 0x1000;
inline constexpr std::uint16_t kEmcyHeartbeat = 0x8130;      //!< life guard / heartbeat error
inline constexpr std::uint16_t kEmcyVelocityLimit = 0x8611;  //!< following error: step beyond qd_max
inline constexpr std::uint16_t kEmcyPositionLimit = 0x8612;  //!< reference limit: target beyond q range
inline constexpr std::uint16_t kEmcySyncWatchdog = 0x8250;   //!< RPDO timeout: no SYNC for 3 periods
inline constexpr std::uint16_t kEmcyInjected = 0xFF00;       //!< device specific: fault injection

//! Short text of an EMCY error code (CiA 301 table 21, the CiA 402 codes above),
//! e.g. 0x8611 "following error"; codes not listed get the text of their class
//! ("monitoring", "device specific", ...).
const char* emcy_text(std::uint16_t error_code) noexcept;

}  // namespace cms::hal::canopen
