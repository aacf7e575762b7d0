/* A small client of rotahrsd's shared-memory snapshot through the C reader
 * (ipc/rotahrs_snapshot.h, librotahrs_snapshot; docs/snapshot-layout.md).
 *
 *   snapshot_reader [NAME [OWNER]]
 *
 * Prints one line, "<result> pitch_deg roll_deg heading_deg sigma_pitch_deg
 * sigma_roll_deg sigma_heading_deg state", or the result and the reason it
 * is not ok. Exit status: the read result (0 ok, 1 stale, 2 no writer,
 * 3 version mismatch or not ours, 4 busy, 5 permission denied), 64 on bad
 * arguments. Build: cc snapshot_reader.c $(pkg-config --cflags --libs rotahrs-snapshot) */
#include <stdio.h>

#include <rotahrs/rotahrs_snapshot.h>

int main(int argc, char** argv) {
  const double deg = 57.29577951308232;
  rotahrs_reader* reader;
  rotahrs_snapshot s;
  rotahrs_read_result r;

  /* 1. One reader for the segment, trusting rotahrsd's user (or OWNER). */
  if (argc > 3) {
    fprintf(stderr, "usage: %s [NAME [OWNER]]\n", argv[0]);
    return 64;
  }
  reader = rotahrs_reader_create_owned(argc > 1 ? argv[1] : NULL, 0, 0, argc > 2 ? argv[2] : NULL);
  if (reader == NULL) {
    fprintf(stderr, "snapshot_reader: invalid segment name '%s'\n", argc > 1 ? argv[1] : ROTAHRS_SHM_DEFAULT_NAME);
    return 64;
  }

  /* 2. One consistent copy; the reader validates, probes the writer's lock, retries. */
  r = rotahrs_reader_read(reader, &s, NULL);

  /* 3. The attitude with its 1-sigma, or why there is none. */
  if (r == ROTAHRS_READ_OK) {
    printf("%s %.6f %.6f %.6f %.6f %.6f %.6f %llu\n", rotahrs_read_result_name(r), s.pitch_rad * deg, s.roll_rad * deg,
           s.heading_rad * deg, s.sigma_pitch_rad * deg, s.sigma_roll_rad * deg, s.sigma_heading_rad * deg,
           (unsigned long long)s.state);
  } else {
    printf("%s: %s\n", rotahrs_read_result_name(r), rotahrs_reader_reason(reader));
  }

  /* 4. Teardown. */
  rotahrs_reader_destroy(reader);
  return (int)r;
}
