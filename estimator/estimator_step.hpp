#pragma once
// One pass of the estimator loop: the only place that decides in which order
// the Navigator is fed. The daemon's estimator thread (from its rings) and
// `rotahrs replay` (from a record log) both call it, so live and replay make
// the same Navigator calls in the same order and give bit-identical outputs.
//
// The order: set_table_status, every encoder sample of the pass, every IMU
// sample of the pass, then next() until it has nothing more. next() returning
// false changes nothing, so a pass without samples needs no replaying.
//
// Pure: the callables supply and receive the data (rings, a log, vectors).
// No allocation here; the callables decide theirs.
#include "estimator/navigator.hpp"

namespace rotahrs {

// next_encoder(EncoderSample&) -> bool, next_imu(ImuSample&) -> bool: the
// next input of this pass, false when there is none.
// imu_added(const ImuSample&, bool accepted): after each add_imu.
// on_output(const NavOutput&): each record the pass produced.
template <typename NextEncoder, typename NextImu, typename ImuAdded, typename OnOutput>
void estimator_step(Navigator& nav, const TableStatus& table, NextEncoder&& next_encoder, NextImu&& next_imu,
                    ImuAdded&& imu_added, OnOutput&& on_output) {
  nav.set_table_status(table);
  for (EncoderSample e; next_encoder(e);) nav.add_encoder(e);
  for (ImuSample s; next_imu(s);) imu_added(s, nav.add_imu(s));
  for (NavOutput out; nav.next(out);) on_output(out);
}

}  // namespace rotahrs
