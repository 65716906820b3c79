#include "server/listen_address.h"

#include <gtest/gtest.h>

#include "base/error.h"

namespace aof::server {

TEST(ListenAddress, LoopbackAndOthers) {
  EXPECT_TRUE(parseListenAddress("127.0.0.1:8765").loopback);
  EXPECT_TRUE(parseListenAddress("127.1.2.3:0").loopback);
  EXPECT_TRUE(parseListenAddress("[::1]:8765").loopback);
  EXPECT_TRUE(parseListenAddress("localhost:80").loopback);
  EXPECT_EQ(parseListenAddress("localhost:80").host, "127.0.0.1");
  EXPECT_FALSE(parseListenAddress("0.0.0.0:8765").loopback);
  EXPECT_FALSE(parseListenAddress("[::]:8765").loopback);
  EXPECT_FALSE(parseListenAddress("192.168.1.5:8765").loopback);
  EXPECT_EQ(parseListenAddress("[::1]:9").url(9), "http://[::1]:9");
  EXPECT_EQ(parseListenAddress("127.0.0.1:0").url(4321), "http://127.0.0.1:4321");
}

TEST(ListenAddress, Refusals) {
  for (const char* bad : {"", "8765", "127.0.0.1", "127.0.0.1:", "127.0.0.1:65536", "127.0.0.1:-1",
                          "example.com:80", "::1:80", "[::1]80", "127.0.0.1:8x"})
    EXPECT_THROW(parseListenAddress(bad), Error) << bad;
}

}  // namespace aof::server
