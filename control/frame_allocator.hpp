#pragma once
// Keeps frame-sized buffers (a 256x256 float IMAGE is 256 KiB) on the heap instead of fresh
// mmap()s. glibc maps every allocation above its mmap threshold (128 KiB at start) anew and
// unmaps it on free, so each received or encoded frame faulted in its 64 pages again: that,
// not the codec, was most of the OpenIGTLink round trip (bench/igtl_roundtrip_bench, 5 -> 0.5
// ms a frame on a 2-core VM). Raising the threshold lets freed frames be reused. Call once at
// the start of a process that streams frames (navigate, scanner-emulator); a no-op off glibc.

namespace mrnav::control {

void keep_frame_buffers_on_heap();

}  // namespace mrnav::control
