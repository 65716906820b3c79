#include <unistd.h>

#include "server/auth.h"

#include <gtest/gtest.h>

#include <fstream>

#include "base/error.h"

namespace aof::server {

TEST(Auth, BearerToken) {
  TokenCheck check("s3cret-token");
  EXPECT_TRUE(check.allows("Bearer s3cret-token"));
  EXPECT_TRUE(check.allows("bearer s3cret-token"));
  EXPECT_FALSE(check.allows("Bearer s3cret-toke"));
  EXPECT_FALSE(check.allows("Bearer s3cret-token "));
  EXPECT_FALSE(check.allows("Basic s3cret-token"));
  EXPECT_FALSE(check.allows(""));
  EXPECT_FALSE(check.allows("Bearer "));
}

TEST(Auth, TokenFile) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("aofield_auth_test_token_" + std::to_string(::getpid()));
  { std::ofstream(path) << "  abc123\n"; }
  EXPECT_EQ(readTokenFile(path), "abc123");
  { std::ofstream(path) << "\n \n"; }
  EXPECT_THROW(readTokenFile(path), Error);
  { std::ofstream(path) << "two words\n"; }
  EXPECT_THROW(readTokenFile(path), Error);
  std::filesystem::remove(path);
  EXPECT_THROW(readTokenFile(path), Error);
}

}  // namespace aof::server
