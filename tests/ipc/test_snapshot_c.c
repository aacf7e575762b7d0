/* The C reader API used from plain C, as another language's FFI would.
 * Called by test_snapshot.cpp after it has published a known snapshot. */
#include <stdio.h>
#include <string.h>

#include "ipc/rotahrs_snapshot.h"

int rotahrs_c_reader_check(const char* name, char* error, unsigned long error_size);

int rotahrs_c_reader_check(const char* name, char* error, unsigned long error_size) {
  rotahrs_snapshot s;
  rotahrs_writer_info info;
  rotahrs_read_result r;
  rotahrs_reader* reader;
  rotahrs_reader* missing;

  if (rotahrs_reader_create("a/b", 0, 0) != NULL) {
    snprintf(error, error_size, "an invalid name was accepted");
    return 1;
  }
  missing = rotahrs_reader_create("rotahrs_test_no_such_segment", 0, 0);
  if (missing == NULL || rotahrs_reader_read(missing, &s, NULL) != ROTAHRS_READ_NO_WRITER) {
    snprintf(error, error_size, "a missing segment was not reported as no writer");
    rotahrs_reader_destroy(missing);
    return 1;
  }
  if (strcmp(rotahrs_reader_reason(missing), "no segment /dev/shm/rotahrs_test_no_such_segment") != 0) {
    snprintf(error, error_size, "reason for a missing segment: '%s'", rotahrs_reader_reason(missing));
    rotahrs_reader_destroy(missing);
    return 1;
  }
  rotahrs_reader_destroy(missing);

  reader = rotahrs_reader_create(name, 0, 0);
  if (reader == NULL) {
    snprintf(error, error_size, "rotahrs_reader_create('%s') failed", name);
    return 1;
  }
  memset(&s, 0, sizeof s);
  r = rotahrs_reader_read(reader, &s, &info);
  if (r != ROTAHRS_READ_OK || strcmp(rotahrs_read_result_name(r), "ok") != 0 ||
      strcmp(rotahrs_reader_reason(reader), "") != 0) {
    snprintf(error, error_size, "read: %s (%s)", rotahrs_read_result_name(r), rotahrs_reader_reason(reader));
    rotahrs_reader_destroy(reader);
    return 1;
  }
  rotahrs_reader_destroy(reader);
  if (s.t_ns != 1000 || s.heading_rad != 1.25 || s.state != ROTAHRS_STATE_RUNNING || s.imu_samples != 77 ||
      info.generation < 1) {
    snprintf(error, error_size, "unexpected content: t_ns %lld heading %g state %llu imu_samples %llu",
             (long long)s.t_ns, s.heading_rad, (unsigned long long)s.state, (unsigned long long)s.imu_samples);
    return 1;
  }
  return 0;
}
