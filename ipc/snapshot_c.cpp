// The C reader API (ipc/rotahrs_snapshot.h) over SnapshotReader: one
// implementation of the read procedure, with no exception crossing into C.
#include <new>

#include "ipc/snapshot.hpp"

struct rotahrs_reader {
  rotahrs::ipc::SnapshotReader impl;
};

namespace {

template <class Out>
rotahrs_read_result read_into(rotahrs_reader* reader, Out* out, rotahrs_writer_info* info) {
  if (reader == nullptr || out == nullptr) return ROTAHRS_READ_NO_WRITER;
  try {
    return static_cast<rotahrs_read_result>(reader->impl.read(*out, info));
  } catch (...) {
    return ROTAHRS_READ_NO_WRITER;  // only allocation can throw here
  }
}

}  // namespace

extern "C" {

rotahrs_reader* rotahrs_reader_create(const char* name, int64_t stale_after_ns, uint32_t max_retries) {
  return rotahrs_reader_create_owned(name, stale_after_ns, max_retries, nullptr);
}

rotahrs_reader* rotahrs_reader_create_owned(const char* name, int64_t stale_after_ns, uint32_t max_retries,
                                            const char* trusted_owner) {
  rotahrs::ipc::ReaderOptions options;
  if (name != nullptr) options.name = name;
  if (trusted_owner != nullptr) options.trusted_owner = trusted_owner;
  if (stale_after_ns > 0) options.stale_after_ns = stale_after_ns;
  if (max_retries > 0) options.max_retries = max_retries;
  try {
    return new rotahrs_reader{rotahrs::ipc::SnapshotReader(std::move(options))};
  } catch (...) {
    return nullptr;  // invalid name or out of memory: documented as NULL
  }
}

void rotahrs_reader_destroy(rotahrs_reader* reader) { delete reader; }

rotahrs_read_result rotahrs_reader_read(rotahrs_reader* reader, rotahrs_snapshot* out, rotahrs_writer_info* info) {
  return read_into(reader, out, info);
}

rotahrs_read_result rotahrs_reader_read_core(rotahrs_reader* reader, rotahrs_snapshot_core* out,
                                             rotahrs_writer_info* info) {
  return read_into(reader, out, info);
}

const char* rotahrs_reader_reason(const rotahrs_reader* reader) {
  return reader == nullptr ? "no reader" : reader->impl.reason().c_str();
}

const char* rotahrs_read_result_name(rotahrs_read_result result) {
  switch (result) {
    case ROTAHRS_READ_OK:
      return "ok";
    case ROTAHRS_READ_STALE:
      return "stale";
    case ROTAHRS_READ_NO_WRITER:
      return "no writer";
    case ROTAHRS_READ_VERSION_MISMATCH:
      return "version mismatch";
    case ROTAHRS_READ_BUSY:
      return "busy";
    case ROTAHRS_READ_PERMISSION_DENIED:
      return "permission denied";
  }
  return "unknown result";
}

}  // extern "C"
