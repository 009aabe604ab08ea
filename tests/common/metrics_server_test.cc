// The metrics endpoint under idle connections: a client that opens TCP
// connections and sends nothing must not starve the scrapes (with civetweb's
// 2 worker threads and no timeout, two of them held every scrape for 30 s).
#include "common/metrics.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "tests/test_util.h"

namespace crowdrl {
namespace {

// A connected TCP socket to 127.0.0.1:port that never sends (-1 on failure).
int IdleConnection(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return -1;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

TEST(MetricsServerTest, IdleConnectionsDoNotStarveScrapes) {
  auto server = MetricsServer::Start("127.0.0.1:0");
  ASSERT_TRUE(server.ok()) << server.status();
  AddCounter((*server)->registry(), "crowdrl_test_total", "a counter").Increment();
  const std::string address = (*server)->address();
  const int port = std::stoi(address.substr(address.rfind(':') + 1));
  std::vector<int> idle;
  for (int i = 0; i < 4; ++i) {
    const int fd = IdleConnection(port);
    ASSERT_GE(fd, 0);
    idle.push_back(fd);
  }
  // Every scrape is answered while they sit there (each within the helper's
  // 10 s; before, each took 30 s and failed).
  for (int i = 0; i < 3; ++i) {
    const auto page = testing::HttpGet(address, "/metrics", 10);
    ASSERT_TRUE(page.has_value()) << "scrape " << i << " starved";
    EXPECT_NE(page->find("crowdrl_test_total 1"), std::string::npos);
  }
  for (const int fd : idle) close(fd);
}

}  // namespace
}  // namespace crowdrl
