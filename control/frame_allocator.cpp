#include "control/frame_allocator.hpp"

#include <cstdlib>  // defines __GLIBC__ where it is glibc

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace mrnav::control {

void keep_frame_buffers_on_heap() {
#if defined(__GLIBC__)
  // Blocks up to 16 MiB (a 256^3 uint8 volume; glibc refuses more than 32 MiB here) from the
  // heap, and trim the heap only when 128 MiB lie free at its top, so the pages of the last
  // frames stay mapped for the next.
  mallopt(M_MMAP_THRESHOLD, 16 << 20);
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
#endif
}

}  // namespace mrnav::control
