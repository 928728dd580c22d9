// GroupReceiver: the bus logger's receive side on an LCM udpm:// bus, which wakes it only when it
// has something to answer.
//
// LCM's own receive thread wakes for every datagram and hands each one to the main thread
// through a pipe: for a logger, which reads everything, that was two wake-ups per burst of
// messages, several bursts per tick. Here the datagrams queue in a socket of their own (`data`,
// joined to the group as LCM joins it: bound to the group's address and port, SO_REUSEADDR,
// the URL's recv_buf_size, kernel receive timestamps), which nobody waits on; a second socket
// (`bell`) on the same group carries a kernel filter (node/socket_filter.hpp) that passes only
// what the logger must answer (the SIM_CLOCKs it acks, heartbeats, AUVSIM_RUN). The logger
// sleeps on the bell (or its 100 ms timer) and then takes everything queued on `data`, in the
// order it arrived, with recvmmsg.
//
// A datagram is an LCM message per LCM's UDP multicast protocol: a short message ("LC02",
// sequence number, channel, NUL, data), or a fragment of a large one ("LC03", sequence number,
// message size, fragment offset, fragment number, fragment count; the first fragment carries the
// channel), reassembled per sender and sequence number as LCM does. The kernel's count of
// datagrams it could not queue (SO_MEMINFO's drops) is reported, so a log that misses a message
// says so.
#pragma once

#include <netinet/in.h>
#include <sys/socket.h>

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "node/socket_filter.hpp"

namespace auvsim {

class GroupReceiver {
 public:
  // channel, data, size, receive time [us since the epoch]
  using Sink = std::function<void(const std::string&, const uint8_t*, int, int64_t)>;

  // Joins the group of the udpm:// URL; false (with `error` set) when the URL is not udpm or a
  // socket cannot be set up.
  bool open(const std::string& url, std::string* error);
  ~GroupReceiver();

  int bellFd() const { return bell_fd_; }
  // The bell passes `channels` and the clocks `gate` lets through (node/socket_filter.hpp).
  bool setBell(const std::vector<std::string>& channels, const ClockGate& gate);
  // Empties the bell (its datagrams only ring it).
  void silenceBell();
  // Hands every complete message queued on the data socket to `sink`, in arrival order; returns
  // how many datagrams it read, -1 on a receive error.
  int drain(const Sink& sink);
  // Datagrams the kernel dropped on the data socket since it was opened (its buffer was full).
  uint32_t overflows() const;

 private:
  struct Partial {
    std::string channel;
    std::vector<uint8_t> data;
    uint32_t remaining = 0;
    int64_t recv_utime = 0;
  };
  using Key = std::tuple<uint32_t, uint16_t, uint32_t>;  // sender address, port, message sequence number

  int joinGroup(const in_addr& group, uint16_t port_be, int recv_buf_size, bool timestamps, std::string* error);
  void datagram(const sockaddr_in& from, const uint8_t* buf, int size, int64_t recv_utime, const Sink& sink);

  int data_fd_ = -1;
  int bell_fd_ = -1;
  std::map<Key, Partial> partials_;  // large messages being reassembled
  std::vector<uint8_t> buffers_;     // kBatch datagrams of up to 64 KiB each
};

}  // namespace auvsim
