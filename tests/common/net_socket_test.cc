// The ZeroMQ transport: messages round-trip over inproc and tcp, the OS picks ports, garbage
// is reported with the sender's identity, SUB conflation keeps only the newest message.

#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>

#include <array>
#include <atomic>
#include <chrono>
#include <thread>

#include "common/io/temp_dir.h"
#include "common/net/endpoint_file.h"
#include "common/net/protocol.h"
#include "common/net/socket.h"

namespace spirl::net {
namespace {

using std::chrono::milliseconds;

proto::Message Request(uint64_t id) {
  proto::Message m;
  m.mutable_sample_request()->set_request_id(id);
  m.mutable_sample_request()->set_batch_size(256);
  return m;
}

TEST(SocketTest, RouterAnswersDealerOverInproc) {
  Socket server(zmq::socket_type::router);
  ASSERT_TRUE(server.Bind("inproc://socket_test_router").ok());
  Socket client(zmq::socket_type::dealer, SocketOptions{.identity = "actor-7"});
  ASSERT_TRUE(client.Connect("inproc://socket_test_router").ok());
  ASSERT_TRUE(client.Send(Request(42)).ok());

  auto got = server.Receive(milliseconds(2000));
  ASSERT_TRUE(got.has_value());
  ASSERT_TRUE(got->status.ok()) << got->status.ToString();
  EXPECT_EQ(got->identity, "actor-7");
  EXPECT_EQ(got->message.sample_request().request_id(), 42u);

  ASSERT_TRUE(server.Send(MakeError("no"), got->identity).ok());
  auto reply = client.Receive(milliseconds(2000));
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->message.error().reason(), "no");
}

TEST(SocketTest, BindToWildcardPortReturnsTheChosenPort) {
  Socket server(zmq::socket_type::router);
  auto bound = server.Bind("tcp://127.0.0.1:*");
  ASSERT_TRUE(bound.ok()) << bound.status().ToString();
  EXPECT_TRUE(bound->starts_with("tcp://127.0.0.1:"));
  EXPECT_NE(bound->find_last_of(':'), std::string::npos);
  EXPECT_NE(*bound, "tcp://127.0.0.1:*");

  Socket client(zmq::socket_type::dealer);
  ASSERT_TRUE(client.Connect(*bound).ok());
  ASSERT_TRUE(client.Send(Request(1), {}, /*dont_wait=*/false).ok());
  auto got = server.Receive(milliseconds(5000));
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->message.sample_request().request_id(), 1u);
}

TEST(SocketTest, BindingAPortInUseIsUnavailable) {
  Socket first(zmq::socket_type::router);
  auto bound = first.Bind("tcp://127.0.0.1:*");
  ASSERT_TRUE(bound.ok());
  Socket second(zmq::socket_type::router);
  auto again = second.Bind(*bound);
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.status().code(), StatusCode::kUnavailable);
}

TEST(SocketTest, MalformedEndpointIsInvalidArgument) {
  Socket s(zmq::socket_type::router);
  EXPECT_EQ(s.Bind("nonsense://x").status().code(), StatusCode::kInvalidArgument);
}

TEST(SocketTest, GarbageBytesAreReportedWithTheSendersIdentity) {
  Socket server(zmq::socket_type::router);
  ASSERT_TRUE(server.Bind("inproc://socket_test_garbage").ok());
  Socket client(zmq::socket_type::dealer, SocketOptions{.identity = "bad"});
  ASSERT_TRUE(client.Connect("inproc://socket_test_garbage").ok());
  ASSERT_TRUE(client.SendBytes("\xff\xff\xff\xff garbage").ok());
  auto got = server.Receive(milliseconds(2000));
  ASSERT_TRUE(got.has_value());
  EXPECT_FALSE(got->status.ok());
  EXPECT_EQ(got->identity, "bad");
  EXPECT_NE(got->status.message().find("malformed"), std::string::npos) << got->status.ToString();
}

TEST(SocketTest, ExtraFramesAreRefused) {
  Socket server(zmq::socket_type::router);
  ASSERT_TRUE(server.Bind("inproc://socket_test_frames").ok());
  Socket client(zmq::socket_type::dealer);
  ASSERT_TRUE(client.Connect("inproc://socket_test_frames").ok());
  client.raw().send(zmq::str_buffer("a"), zmq::send_flags::sndmore);
  client.raw().send(zmq::str_buffer("b"), zmq::send_flags::none);
  auto got = server.Receive(milliseconds(2000));
  ASSERT_TRUE(got.has_value());
  EXPECT_FALSE(got->status.ok());
  EXPECT_NE(got->status.message().find("got 2"), std::string::npos) << got->status.ToString();
}

TEST(SocketTest, OversizedMessagesNeverArrive) {
  Socket server(zmq::socket_type::router, SocketOptions{.max_message_bytes = 1024});
  auto bound = server.Bind("tcp://127.0.0.1:*");
  ASSERT_TRUE(bound.ok());
  Socket client(zmq::socket_type::dealer);
  ASSERT_TRUE(client.Connect(*bound).ok());
  ASSERT_TRUE(client.SendBytes(std::string(4096, 'x'), {}, false).ok());
  EXPECT_FALSE(server.Receive(milliseconds(300)).has_value());
  // The server keeps serving other peers.
  Socket good(zmq::socket_type::dealer);
  ASSERT_TRUE(good.Connect(*bound).ok());
  ASSERT_TRUE(good.Send(Request(5), {}, false).ok());
  auto got = server.Receive(milliseconds(5000));
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->message.sample_request().request_id(), 5u);
}

TEST(SocketTest, ConflatingSubscriberKeepsOnlyTheNewestMessage) {
  Socket pub(zmq::socket_type::pub);
  ASSERT_TRUE(pub.Bind("inproc://socket_test_pub").ok());
  Socket sub(zmq::socket_type::sub, SocketOptions{.conflate = true});
  sub.SubscribeAll();
  ASSERT_TRUE(sub.Connect("inproc://socket_test_pub").ok());
  // PUB drops messages until the subscription arrives: publish until one gets through.
  std::optional<Received> first;
  for (int i = 0; i < 500 && !first; ++i) {
    ASSERT_TRUE(pub.Send(Request(0)).ok());
    first = sub.Receive(milliseconds(10));
  }
  ASSERT_TRUE(first.has_value());
  for (uint64_t v = 1; v <= 20; ++v) ASSERT_TRUE(pub.Send(Request(v)).ok());
  uint64_t last = 0;
  int received = 0;
  while (auto r = sub.Receive(milliseconds(200))) {
    last = r->message.sample_request().request_id();
    ++received;
  }
  EXPECT_EQ(last, 20u);
  EXPECT_LT(received, 20);
}

TEST(SocketTest, WaitReadableSaysWhichSocketHasData) {
  Socket a(zmq::socket_type::pull), b(zmq::socket_type::pull);
  ASSERT_TRUE(a.Bind("inproc://socket_test_a").ok());
  ASSERT_TRUE(b.Bind("inproc://socket_test_b").ok());
  Socket to_b(zmq::socket_type::push);
  ASSERT_TRUE(to_b.Connect("inproc://socket_test_b").ok());
  ASSERT_TRUE(to_b.Send(Request(3)).ok());
  std::array<Socket*, 2> sockets{&a, &b};
  std::vector<bool> ready = WaitReadable(sockets, milliseconds(2000));
  EXPECT_FALSE(ready[0]);
  EXPECT_TRUE(ready[1]);
}

void IgnoreSignal(int) {}

TEST(SocketTest, ASignalDuringAWaitIsNotAnError) {
  struct sigaction action {};
  action.sa_handler = IgnoreSignal;  // no SA_RESTART: the poll is interrupted with EINTR
  struct sigaction previous {};
  ASSERT_EQ(sigaction(SIGUSR1, &action, &previous), 0);
  Socket s(zmq::socket_type::pull);
  ASSERT_TRUE(s.Bind("inproc://socket_test_signal").ok());
  const pthread_t waiter = pthread_self();
  std::atomic<bool> done{false};
  std::thread signaller([&] {
    while (!done.load()) {
      pthread_kill(waiter, SIGUSR1);
      std::this_thread::sleep_for(milliseconds(5));
    }
  });
  std::optional<Received> got;
  EXPECT_NO_THROW(got = s.Receive(milliseconds(100)));
  std::array<Socket*, 1> sockets{&s};
  EXPECT_NO_THROW(WaitReadable(sockets, milliseconds(100)));
  done.store(true);
  signaller.join();
  sigaction(SIGUSR1, &previous, nullptr);
  EXPECT_FALSE(got.has_value());
}

TEST(EndpointFileTest, WaitReturnsTheWrittenEndpoints) {
  auto dir = io::TempDirectory::Create();
  ASSERT_TRUE(dir.ok());
  const std::string path = dir->File("replay.endpoints");
  proto::Endpoints e;
  e.set_replay("tcp://127.0.0.1:1234");
  std::thread writer([&] { ASSERT_TRUE(WriteEndpointFile(path, e).ok()); });
  auto got = WaitForEndpointFile(path, milliseconds(5000));
  writer.join();
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  EXPECT_EQ(got->replay(), "tcp://127.0.0.1:1234");
}

TEST(EndpointFileTest, WaitTimesOutNamingTheFile) {
  auto got = WaitForEndpointFile("/nonexistent/dir/x.endpoints", milliseconds(30));
  ASSERT_FALSE(got.ok());
  EXPECT_NE(got.status().message().find("x.endpoints"), std::string::npos);
}

TEST(EndpointFileTest, WildcardBindsBecomeLoopbackAddresses) {
  EXPECT_EQ(ConnectableEndpoint("tcp://0.0.0.0:7460"), "tcp://127.0.0.1:7460");
  EXPECT_EQ(ConnectableEndpoint("tcp://10.0.0.2:7460"), "tcp://10.0.0.2:7460");
}

}  // namespace
}  // namespace spirl::net
