// Memory hint for large, freshly allocated point buffers.
#ifndef CALIB_CLOUD_HUGE_PAGES_H_
#define CALIB_CLOUD_HUGE_PAGES_H_

#include <cstddef>

namespace calib::cloud {

// Asks the kernel for transparent huge pages on the 2 MB-aligned interior of a fresh, not
// yet touched buffer of `bytes` bytes at `data`: a 12 MB cloud then costs a few page faults
// instead of 3000, which dominate filling a new buffer on virtual machines. A hint only:
// does nothing for buffers under 4 MB or where madvise(MADV_HUGEPAGE) is unavailable, and
// ignores errors.
void AdviseHugePages(const void* data, std::size_t bytes);

}  // namespace calib::cloud

#endif  // CALIB_CLOUD_HUGE_PAGES_H_
