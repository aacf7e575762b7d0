#pragma once
// The one list of each enumeration and of the status flags of the snapshot
// (ipc/rotahrs_snapshot.h), with the name people see (`rotahrs get/watch`,
// logs, command replies). The C header spells its enums out for readers in
// other languages; everything that mirrors them is checked against these
// lists when it compiles, every value and every enumerator:
//   the C header's enums and flags   ipc/snapshot_enums.cpp
//   the IDL's enums (idlc's C)       ipc/dds.cpp
//   the daemon's enums and states    daemon/snapshot_sink.cpp
//
// A list is rows X(prefix, SUFFIX, "name") in value order from 0 (flags: row
// i is bit i), so that one row names ROTAHRS_STATE_<SUFFIX> and
// rotahrs_dds_STATE_<SUFFIX> alike by pasting the prefix.
#include <cstdint>
#include <initializer_list>
#include <string>

#include "ipc/rotahrs_snapshot.h"

// clang-format off
#define ROTAHRS_STATE_LIST(X, P)                                             \
  X(P, STARTING, "starting") X(P, ALIGNING, "aligning") X(P, RUNNING, "running") \
  X(P, CALIBRATING, "calibrating") X(P, PARKED, "parked") X(P, FAULT, "fault")
#define ROTAHRS_MODE_LIST(X, P) X(P, ROTATING, "rotating") X(P, FIXED, "fixed")
#define ROTAHRS_CAL_LIST(X, P) X(P, NONE, "none") X(P, RUNNING, "running") X(P, DONE, "done") X(P, FAILED, "failed")
#define ROTAHRS_TABLE_LIST(X, P) X(P, HOLDING, "holding") X(P, SCHEME, "scheme") X(P, MOVING, "moving")
#define ROTAHRS_SOURCE_LIST(X, P) X(P, SIM, "sim") X(P, HARDWARE, "hardware") X(P, REPLAY, "replay")
#define ROTAHRS_FLAG_LIST(X, P)                                                             \
  X(P, ALIGNED, "aligned") X(P, HEADING_SET, "heading-set") X(P, IMU_TIMEOUT, "imu-timeout") \
  X(P, ENCODER_TIMEOUT, "encoder-timeout") X(P, TABLE_FAULT, "table-fault")                  \
  X(P, SENSOR_SATURATED, "saturated") X(P, HEADING_UNKNOWN, "heading-unknown") X(P, GYRO_CAL, "gyro-cal")   \
  X(P, GYROCOMPASS, "gyrocompass")

// Row expanders.
#define ROTAHRS_ROW_VALUE(P, S, N) P##S,
#define ROTAHRS_ROW_NAME(P, S, N) N,
#define ROTAHRS_ROW_CASE(P, S, N) case P##S:
#define ROTAHRS_PAIR_CASE_A(a, b) case a:
#define ROTAHRS_PAIR_CASE_B(a, b) case b:
#define ROTAHRS_PAIR_EQUAL(a, b) && ::rotahrs::ipc::same_value(a, b)

// True; and its switch, which has no default, does not compile unless CASES
// names every enumerator of E (-Wswitch, made an error by the macros below
// whatever the warning flags) and each only once (duplicate case).
#define ROTAHRS_CASES_COVER(E, CASES) \
  ([](E v) constexpr { switch (v) { CASES break; } return true; }(E{}))

// Compile-time: enum E has exactly the rows of LIST (prefixed by P), each
// with the value of its row index.
#define ROTAHRS_ASSERT_LIST(E, LIST, P)                                                  \
  _Pragma("GCC diagnostic push") _Pragma("GCC diagnostic error \"-Wswitch\"")            \
  static_assert(::rotahrs::ipc::values_are_indices<E>({LIST(ROTAHRS_ROW_VALUE, P)}) &&   \
                ROTAHRS_CASES_COVER(E, LIST(ROTAHRS_ROW_CASE, P)),                       \
                #E " must have exactly the enumerators of " #LIST ", in its order from 0"); \
  _Pragma("GCC diagnostic pop")

// Compile-time: enums A and B pair up one to one (PAIRS(X) gives X(a, b)
// rows), each pair with the same value; for mirrors whose names differ.
#define ROTAHRS_ASSERT_TWINS(A, B, PAIRS)                                               \
  _Pragma("GCC diagnostic push") _Pragma("GCC diagnostic error \"-Wswitch\"")           \
  static_assert(true PAIRS(ROTAHRS_PAIR_EQUAL) &&                                       \
                ROTAHRS_CASES_COVER(A, PAIRS(ROTAHRS_PAIR_CASE_A)) &&                   \
                ROTAHRS_CASES_COVER(B, PAIRS(ROTAHRS_PAIR_CASE_B)),                     \
                #A " and " #B " must pair up enumerator by enumerator, with equal values"); \
  _Pragma("GCC diagnostic pop")
// clang-format on

namespace rotahrs::ipc {

template <class A, class B>
constexpr bool same_value(A a, B b) {
  return static_cast<long long>(a) == static_cast<long long>(b);
}

template <class E>
constexpr bool values_are_indices(std::initializer_list<E> values) {
  long long i = 0;
  for (const E v : values)
    if (static_cast<long long>(v) != i++) return false;
  return true;
}

// Names of the snapshot's words for people; "unknown" for a value outside the list.
const char* state_name(std::uint64_t state);  // "running", ...
const char* mode_name(std::uint64_t mode);    // "rotating", "fixed"
const char* calibration_state_name(std::uint64_t calibration_state);
const char* table_activity_name(std::uint64_t activity);  // "holding", "scheme", "moving"
const char* source_name(std::uint64_t source);            // "sim", "hardware", "replay"
// "aligned,heading-unknown", "-" for none; a reserved bit as "bit<N>".
// Allocates: tools only, never on a real-time path.
std::string flag_names(std::uint64_t status_flags);

}  // namespace rotahrs::ipc
