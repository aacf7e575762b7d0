// Proof that the compile-time contract checks bite (ipc/snapshot_enums.hpp):
// built with -fsyntax-only once per ROTAHRS_DRIFT case by ctest, each case
// must fail with its own diagnostic, and case 0 (no drift) must compile, so
// that a failure is the check's and not a broken command line.
#include "ipc/snapshot_enums.hpp"

#ifndef ROTAHRS_DRIFT
#error "define ROTAHRS_DRIFT (0: none, 1..4: the drift to detect)"
#endif

#if ROTAHRS_DRIFT == 1
// An enumerator added on one side only.
enum mirror { M_STARTING, M_ALIGNING, M_RUNNING, M_CALIBRATING, M_PARKED, M_FAULT, M_EXTRA };
#elif ROTAHRS_DRIFT == 2
// The same enumerators, two values swapped.
enum mirror { M_STARTING, M_ALIGNING, M_CALIBRATING, M_RUNNING, M_PARKED, M_FAULT };
#else
enum mirror { M_STARTING, M_ALIGNING, M_RUNNING, M_CALIBRATING, M_PARKED, M_FAULT };
#endif
ROTAHRS_ASSERT_LIST(mirror, ROTAHRS_STATE_LIST, M_)

enum class Ours : unsigned { kA, kB, kC };
#if ROTAHRS_DRIFT == 3
enum theirs { T_A, T_B, T_C, T_D };  // a fourth on their side
#elif ROTAHRS_DRIFT == 4
enum theirs { T_A, T_C, T_B };  // the same names, two values swapped
#else
enum theirs { T_A, T_B, T_C };
#endif
#define PAIRS(X) X(Ours::kA, T_A) X(Ours::kB, T_B) X(Ours::kC, T_C)
ROTAHRS_ASSERT_TWINS(Ours, theirs, PAIRS)

int main() { return 0; }
