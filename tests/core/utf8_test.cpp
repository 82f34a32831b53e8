#include "core/utf8.hpp"

#include <gtest/gtest.h>

#include "core/error.hpp"

namespace mrnav {
namespace {

TEST(ValidUtf8, KeepsValidTextAndReadsOtherBytesAsLatin1) {
  EXPECT_EQ(valid_utf8("plain ascii"), "plain ascii");
  EXPECT_EQ(valid_utf8("M\u00fcller \u041c\u0440\u0442 \U0001F600"), "M\u00fcller \u041c\u0440\u0442 \U0001F600");
  EXPECT_EQ(valid_utf8("M\xFCller"), "M\u00fcller");
  // RFC 3629's invalid forms: an overlong "/", a UTF-16 surrogate, beyond U+10FFFF, a cut sequence.
  EXPECT_EQ(valid_utf8("\xC0\xAF"), "\u00c0\u00af");
  EXPECT_EQ(valid_utf8("\xED\xA0\x80"), "\u00ed\u00a0\u0080");
  EXPECT_EQ(valid_utf8("\xF4\x90\x80\x80"), "\u00f4\u0090\u0080\u0080");
  EXPECT_EQ(valid_utf8("ab\xE2\x82"), "ab\u00e2\u0082");
}

TEST(QuoteFound, OneShortPrintableLine) {
  EXPECT_EQ(quote_found("abc"), "abc");
  EXPECT_EQ(quote_found("a\nb\xFF"), "a\\x0Ab\\xFF");
  EXPECT_EQ(quote_found(std::string(1000, ']'), 10), "]]]]]]]]]]...");
}

}  // namespace
}  // namespace mrnav
