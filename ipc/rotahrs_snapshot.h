/* rotahrs shared-memory snapshot: binary layout and C reader API.
 *
 * This header is the normative definition of the layout; docs/snapshot-layout.md
 * explains it for readers written in other languages. Plain C (C99 plus
 * _Static_assert) so that any language with a C FFI can use the reader.
 *
 * The segment is a POSIX shared-memory object (shm_open name "/<name>",
 * default "rotahrs"), little-endian, every field 8 bytes and 8-byte aligned so
 * that each can be read with one atomic 64-bit load. Layout changes bump
 * ROTAHRS_SHM_LAYOUT_VERSION; readers refuse any other version.
 */
#ifndef ROTAHRS_IPC_ROTAHRS_SNAPSHOT_H
#define ROTAHRS_IPC_ROTAHRS_SNAPSHOT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#define ROTAHRS_STATIC_ASSERT(cond, msg) static_assert(cond, msg)
#else
#define ROTAHRS_STATIC_ASSERT(cond, msg) _Static_assert(cond, msg)
#endif

/* ---- segment header: byte offsets from the start of the mapping ---- */
#define ROTAHRS_SHM_MAGIC 0x3153524841544F52ull /* bytes "ROTAHRS1" */
/* 4: source (simulated rig, hardware, replay) appended; history in docs/snapshot-layout.md */
#define ROTAHRS_SHM_LAYOUT_VERSION 4u
#define ROTAHRS_SHM_DEFAULT_NAME "rotahrs"
/* The packaged daemon user (systemd/rotahrsd.service): readers trust segments
   owned by it or by their own user only (docs/snapshot-layout.md). */
#define ROTAHRS_SHM_DEFAULT_OWNER "rotahrs"

enum {
  ROTAHRS_SHM_OFF_MAGIC = 0,          /* u64, written last by the writer (release) */
  ROTAHRS_SHM_OFF_LAYOUT_VERSION = 8, /* u64 */
  ROTAHRS_SHM_OFF_SEGMENT_SIZE = 16,  /* u64, bytes of the whole segment */
  ROTAHRS_SHM_OFF_SNAPSHOT_SIZE = 24, /* u64, bytes of the snapshot block */
  ROTAHRS_SHM_OFF_WRITER_PID = 32,    /* u64 */
  ROTAHRS_SHM_OFF_WRITER_START = 40,  /* i64, CLOCK_REALTIME ns at writer start */
  ROTAHRS_SHM_OFF_GENERATION = 48,    /* u64, previous segment's + 1, first is 1 */
  ROTAHRS_SHM_OFF_HEARTBEAT = 56,     /* i64, CLOCK_MONOTONIC ns, updated while alive */
  ROTAHRS_SHM_OFF_SEQ = 64,           /* u64 seqlock counter: odd = write in progress */
  ROTAHRS_SHM_OFF_SNAPSHOT = 128      /* rotahrs_snapshot, see below */
};

/* ---- enumerations carried in the snapshot (as u64) ----
 * Each is mirrored elsewhere; the build fails if a value drifts (the checks
 * and the one list of names: ipc/snapshot_enums.hpp, ipc/dds.cpp,
 * daemon/snapshot_sink.cpp). Values are contiguous from 0. */

/* Daemon state; value for value rotahrs::dds::SystemState (idl/rotahrs.idl). */
enum rotahrs_state {
  ROTAHRS_STATE_STARTING = 0,
  ROTAHRS_STATE_ALIGNING = 1,
  ROTAHRS_STATE_RUNNING = 2,
  ROTAHRS_STATE_CALIBRATING = 3,
  ROTAHRS_STATE_PARKED = 4,
  ROTAHRS_STATE_FAULT = 5
};

/* Table operation (the paper's AHWR / AHNR); rotahrs::dds::Status.mode carries it as a number. */
enum rotahrs_mode { ROTAHRS_MODE_ROTATING = 0, ROTAHRS_MODE_FIXED = 1 };

/* Installation calibration; value for value rotahrs::dds::CalibrationState. */
enum rotahrs_calibration_state {
  ROTAHRS_CAL_NONE = 0,
  ROTAHRS_CAL_RUNNING = 1,
  ROTAHRS_CAL_DONE = 2,
  ROTAHRS_CAL_FAILED = 3
};

/* What the table is commanded to do. */
enum rotahrs_table_activity {
  /* standing still (before the scheme, parked, calibration dwell, stall) */
  ROTAHRS_TABLE_HOLDING = 0,
  /* running the rotary scheme: scheme_step and step_phase apply */
  ROTAHRS_TABLE_SCHEME = 1,
  /* a point-to-point move (homing, parking, calibration): step_phase applies */
  ROTAHRS_TABLE_MOVING = 2
};

/* Where the samples come from (version 4); value for value rotahrs::dds::DataSource.
   Anything but HARDWARE is not the vehicle's attitude. */
enum rotahrs_source {
  /* the simulated rig: a simulated IMU or table (either one suffices) */
  ROTAHRS_SOURCE_SIM = 0,
  /* the vehicle's own IMU and table (imu.backend iio, motor.backend gpiod) */
  ROTAHRS_SOURCE_HARDWARE = 1,
  /* a record log played back (replay.log), nothing simulated */
  ROTAHRS_SOURCE_REPLAY = 2
};

/* status_flags bits; unassigned bits are zero and reserved. */
/* attitude initialised (levelling done) */
#define ROTAHRS_FLAG_ALIGNED (1ull << 0)
/* a set-heading command has set the heading since the writer started */
#define ROTAHRS_FLAG_HEADING_SET (1ull << 1)
/* no IMU sample within its period */
#define ROTAHRS_FLAG_IMU_TIMEOUT (1ull << 2)
/* no table encoder reading: angles extrapolated */
#define ROTAHRS_FLAG_ENCODER_TIMEOUT (1ull << 3)
/* commanded and measured angles disagree, or the rotation stopped */
#define ROTAHRS_FLAG_TABLE_FAULT (1ull << 4)
/* a gyro or accelerometer sample at full scale in the last 1 s */
#define ROTAHRS_FLAG_SENSOR_SATURATED (1ull << 5)
/* version 3: no heading reference exists: heading_rad is relative to an arbitrary
   start and sigma_heading_rad is pi (180 deg); pitch and roll are unaffected */
#define ROTAHRS_FLAG_HEADING_UNKNOWN (1ull << 6)
/* version 3: the online gyro scale-factor/misalignment fit is being removed */
#define ROTAHRS_FLAG_GYRO_CAL (1ull << 7)
/* aligning by gyrocompass (north from the Earth rate): heading_rad and
   sigma_heading_rad are the north found so far and its 1-sigma (pi, with
   HEADING_UNKNOWN, until the fit has one) */
#define ROTAHRS_FLAG_GYROCOMPASS (1ull << 8)
/* Every assigned bit; a new flag extends it (the name table is checked against it). */
#define ROTAHRS_FLAG_ASSIGNED ((1ull << 9) - 1u)

/* ---- the snapshot: one estimator output; offsets from ROTAHRS_SHM_OFF_SNAPSHOT ----
 * Frames as in docs/design.md sec. 2: n = ENU, d = vehicle (x right, y
 * forward, z up). The estimator thread fills this and calls publish. */
typedef struct rotahrs_snapshot {
  int64_t t_ns;               /*   0 IMU sample time, CLOCK_MONOTONIC ns */
  uint64_t output_count;      /*   8 estimator outputs since writer start */
  double q_d_n[4];            /*  16 vehicle attitude quaternion d -> n, w x y z */
  double pitch_rad;           /*  48 3-1-2 Euler angles of C_d_n */
  double roll_rad;            /*  56 */
  double heading_rad;         /*  64 compass heading, clockwise from north, [0, 2 pi) */
  double w_nd_d_rad_s[3];     /*  72 vehicle rate relative to n (Earth rate removed), in d; was gyro_d_rad_s */
  double accel_d_m_s2[3];     /*  96 specific force f_d */
  double sigma_pitch_rad;     /* 120 1-sigma uncertainty */
  double sigma_roll_rad;      /* 128 */
  double sigma_heading_rad;   /* 136 pi while ROTAHRS_FLAG_HEADING_UNKNOWN */
  double table_az_rad;        /* 144 outer gimbal (z) encoder angle */
  double table_ay_rad;        /* 152 inner gimbal (y) encoder angle */
  uint64_t state;             /* 160 enum rotahrs_state */
  uint64_t mode;              /* 168 enum rotahrs_mode */
  uint64_t calibration_state; /* 176 enum rotahrs_calibration_state */
  uint64_t status_flags;      /* 184 ROTAHRS_FLAG_* */
  uint64_t imu_samples;       /* 192 counters since writer start */
  uint64_t imu_dropped;       /* 200 */
  uint64_t encoder_samples;   /* 208 */
  uint64_t commands_accepted; /* 216 */
  uint64_t commands_rejected; /* 224 */
  /* version 2: the table's operation, as of the latest motor period */
  uint64_t table_activity;     /* 232 enum rotahrs_table_activity */
  uint64_t scheme_step;        /* 240 index of the scheme step being turned or dwelt after, 0-based */
  uint64_t scheme_steps;       /* 248 steps in one cycle of the scheme */
  uint64_t scheme_cycles;      /* 256 cycles completed since the scheme last started from home */
  double step_phase;           /* 264 0..1 through the current turn or move; 1 while dwelling after it */
  double calibration_progress; /* 272 0..1 through the installation calibration procedure */
  /* version 2: samples written to each DDS topic since writer start (0 without DDS); rates by difference */
  uint64_t dds_attitude_samples; /* 280 rotahrs/attitude */
  uint64_t dds_ros_imu_samples;  /* 288 the ROS 2 Imu topic (outputs.ros_imu_topic) */
  uint64_t dds_status_samples;   /* 296 rotahrs/status */
  uint64_t dds_imu_raw_samples;  /* 304 rotahrs/imu_raw */
  /* version 4 */
  uint64_t source;  /* 312 enum rotahrs_source, fixed for the writer's life */
} rotahrs_snapshot; /* 320 bytes = 40 words */

#define ROTAHRS_SNAPSHOT_WORDS 40u
#define ROTAHRS_SHM_SEGMENT_SIZE (ROTAHRS_SHM_OFF_SNAPSHOT + 8u * ROTAHRS_SNAPSHOT_WORDS)

/* The layout is a contract: any change must fail to compile here first. */
ROTAHRS_STATIC_ASSERT(sizeof(double) == 8 && sizeof(rotahrs_snapshot) == 8 * ROTAHRS_SNAPSHOT_WORDS,
                      "rotahrs_snapshot must be 40 packed 8-byte words");
ROTAHRS_STATIC_ASSERT(offsetof(rotahrs_snapshot, q_d_n) == 16, "layout");
ROTAHRS_STATIC_ASSERT(offsetof(rotahrs_snapshot, w_nd_d_rad_s) == 72, "layout");
ROTAHRS_STATIC_ASSERT(offsetof(rotahrs_snapshot, accel_d_m_s2) == 96, "layout");
ROTAHRS_STATIC_ASSERT(offsetof(rotahrs_snapshot, table_ay_rad) == 152, "layout");
ROTAHRS_STATIC_ASSERT(offsetof(rotahrs_snapshot, state) == 160, "layout");
ROTAHRS_STATIC_ASSERT(offsetof(rotahrs_snapshot, status_flags) == 184, "layout");
ROTAHRS_STATIC_ASSERT(offsetof(rotahrs_snapshot, commands_rejected) == 224, "layout");
ROTAHRS_STATIC_ASSERT(offsetof(rotahrs_snapshot, table_activity) == 232, "layout");
ROTAHRS_STATIC_ASSERT(offsetof(rotahrs_snapshot, step_phase) == 264, "layout");
ROTAHRS_STATIC_ASSERT(offsetof(rotahrs_snapshot, dds_attitude_samples) == 280, "layout");
ROTAHRS_STATIC_ASSERT(offsetof(rotahrs_snapshot, dds_imu_raw_samples) == 304, "layout");
ROTAHRS_STATIC_ASSERT(offsetof(rotahrs_snapshot, source) == 312, "layout");

/* ---- reader API ---- */
typedef enum rotahrs_read_result {
  ROTAHRS_READ_OK = 0,               /* fresh, consistent copy */
  ROTAHRS_READ_STALE = 1,            /* writer alive but heartbeat old or nothing published yet;
                                        the copy (if any) is consistent but old */
  ROTAHRS_READ_NO_WRITER = 2,        /* no segment, or no live writer: nobody holds its lock, or
                                        its heartbeat lies in the future */
  ROTAHRS_READ_VERSION_MISMATCH = 3, /* a segment of another layout version or not ours (also
                                        anything but a regular file at the name, e.g. a FIFO) */
  ROTAHRS_READ_BUSY = 4,             /* writer alive, retries exhausted; try again */
  ROTAHRS_READ_PERMISSION_DENIED = 5 /* the segment exists but this user may not open it (EACCES) */
} rotahrs_read_result;

typedef struct rotahrs_writer_info {
  uint64_t generation;
  uint64_t writer_pid;
  int64_t writer_start_realtime_ns;
  int64_t heartbeat_age_ns; /* now - heartbeat, CLOCK_MONOTONIC */
  uint64_t layout_version;  /* the segment's; with VERSION_MISMATCH the one found (0: not a rotahrs segment) */
} rotahrs_writer_info;

/* What a high-rate local consumer (a control loop) reads: the snapshot's
 * words 0-11 (time to the vehicle rate), then state and status_flags, read
 * under the same seqlock and checks as the whole snapshot but from fewer
 * cache lines (docs/snapshot-layout.md, "Reading part of it"). */
typedef struct rotahrs_snapshot_core {
  int64_t t_ns;          /* as rotahrs_snapshot's */
  uint64_t output_count; /* ... */
  double q_d_n[4];
  double pitch_rad;
  double roll_rad;
  double heading_rad;
  double w_nd_d_rad_s[3];
  uint64_t state;        /* the snapshot's word 20 */
  uint64_t status_flags; /* the snapshot's word 23 */
} rotahrs_snapshot_core; /* 112 bytes = 14 words */

ROTAHRS_STATIC_ASSERT(sizeof(rotahrs_snapshot_core) == 8 * 14 &&
                          offsetof(rotahrs_snapshot_core, w_nd_d_rad_s) == offsetof(rotahrs_snapshot, w_nd_d_rad_s) &&
                          offsetof(rotahrs_snapshot_core, state) == offsetof(rotahrs_snapshot, accel_d_m_s2),
                      "the core is the snapshot's leading words, then state and status_flags");

typedef struct rotahrs_reader rotahrs_reader;

/* name: segment name without '/', NULL for ROTAHRS_SHM_DEFAULT_NAME.
 * stale_after_ns <= 0 and max_retries == 0 select the defaults (500 ms, 1000).
 * Returns NULL if the name is invalid or memory is short. Never blocks. */
rotahrs_reader* rotahrs_reader_create(const char* name, int64_t stale_after_ns, uint32_t max_retries);
/* The same, trusting segments of the user trusted_owner (rotahrsd's user, by
 * name; NULL for ROTAHRS_SHM_DEFAULT_OWNER) besides the reader's own: anyone
 * else's segment, or one that group or others may write, reads as
 * ROTAHRS_READ_VERSION_MISMATCH with the reason (docs/security.md). */
rotahrs_reader* rotahrs_reader_create_owned(const char* name, int64_t stale_after_ns, uint32_t max_retries,
                                            const char* trusted_owner);
void rotahrs_reader_destroy(rotahrs_reader* reader);

/* Copies the latest snapshot into *out when the result is OK or STALE (with
 * data); fills *info (may be NULL) whenever a segment is attached, and its
 * layout_version alone on VERSION_MISMATCH.
 * Re-attaches by itself after a writer restart. Not thread-safe per reader:
 * use one reader per thread. */
rotahrs_read_result rotahrs_reader_read(rotahrs_reader* reader, rotahrs_snapshot* out, rotahrs_writer_info* info);

/* The same for the core words only (rotahrs_snapshot_core): the same
 * results, reasons and *info. About half the cost of the whole read. */
rotahrs_read_result rotahrs_reader_read_core(rotahrs_reader* reader, rotahrs_snapshot_core* out,
                                             rotahrs_writer_info* info);

/* "ok", "stale", "no writer", "version mismatch", "busy", "permission denied". */
const char* rotahrs_read_result_name(rotahrs_read_result result);

/* Why the last read was not OK, in words naming the file (e.g. "/dev/shm/rotahrs is
 * a FIFO, not a regular file"); "" after OK or before the first read. Valid until
 * the next read or destroy; never NULL. */
const char* rotahrs_reader_reason(const rotahrs_reader* reader);

#ifdef __cplusplus
}
#endif
#endif /* ROTAHRS_IPC_ROTAHRS_SNAPSHOT_H */
