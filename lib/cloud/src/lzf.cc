// See lzf.h.
#include "lzf.h"

#include <cstring>

namespace calib::cloud::internal {

bool LzfDecompress(const unsigned char* in, std::size_t in_len, unsigned char* out,
                   std::size_t out_len) {
  const unsigned char* ip = in;
  const unsigned char* const in_end = in + in_len;
  unsigned char* op = out;
  unsigned char* const out_end = out + out_len;
  while (ip < in_end) {
    std::size_t ctrl = *ip++;
    if (ctrl < 32) {  // literal run of ctrl + 1 bytes
      const std::size_t len = ctrl + 1;
      if (static_cast<std::size_t>(in_end - ip) < len ||
          static_cast<std::size_t>(out_end - op) < len) {
        return false;
      }
      std::memcpy(op, ip, len);
      op += len;
      ip += len;
    } else {  // back reference
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_end) return false;
        len += *ip++;
      }
      if (ip >= in_end) return false;
      const std::size_t back = ((ctrl & 0x1f) << 8) + *ip++ + 1;
      len += 2;
      if (back > static_cast<std::size_t>(op - out) ||
          static_cast<std::size_t>(out_end - op) < len) {
        return false;
      }
      const unsigned char* ref = op - back;
      for (std::size_t k = 0; k < len; ++k) *op++ = *ref++;  // may overlap
    }
  }
  return op == out_end;
}

}  // namespace calib::cloud::internal
