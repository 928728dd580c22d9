// GroupReceiver: a process's own receive side on an LCM udpm:// bus, in its own thread (header-only:
// the bus logger and the plant use it).
//
// LCM's own receive thread wakes for every datagram and hands each one to the main thread
// through a pipe: for a logger, which reads everything, that was two wake-ups per burst of
// messages, several bursts per tick. Here the datagrams queue in a socket of their own (`data`,
// joined to the group as LCM joins it: bound to the group's address and port, SO_REUSEADDR,
// the URL's recv_buf_size, kernel receive timestamps), which nobody waits on; a second socket
// (`bell`) on the same group carries a kernel filter (node/socket_filter.hpp) that passes only
// what the logger must answer (the SIM_CLOCKs it acks, heartbeats, AUVSIM_RUN). The logger
// sleeps on the bell (or its 100 ms timer) and then takes everything queued on `data`, in the
// order it arrived, with recvmmsg. The plant, which reads only commands and acks, has no bell: it
// filters the data socket itself (setFilter) and waits on it (dataFd), instead of LCM's receive
// thread handing each burst over through a pipe and a lock.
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

#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/sock_diag.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "node/socket_filter.hpp"

namespace auvsim {

class GroupReceiver {
 public:
  // channel, data, size, receive time [us since the epoch]
  using Sink = std::function<void(const std::string&, const uint8_t*, int, int64_t)>;

  // Joins the group of the udpm:// URL (with a bell socket when `bell`); false (with `error` set)
  // when the URL is not udpm or a socket cannot be set up.
  bool open(const std::string& url, std::string* error, bool bell = true);
  ~GroupReceiver();

  int bellFd() const { return bell_fd_; }
  int dataFd() const { return data_fd_; }
  // The data socket passes only `channels` (no bell: the process waits on the data socket).
  bool setFilter(const std::vector<std::string>& channels) { return attachFilter(data_fd_, lcmChannelFilter(channels)); }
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

// ---------------------------------------------------------------------------------- definitions


namespace group_receiver_detail {
constexpr int kBatch = 16;                 // datagrams per recvmmsg (1 MiB of buffers)
constexpr int kMaxDatagram = 65536;
constexpr uint32_t kShortMagic = 0x4C433032;  // "LC02"
constexpr uint32_t kLongMagic = 0x4C433033;   // "LC03"
constexpr int kShortHeader = 8;           // magic, sequence number
constexpr int kLongHeader = 20;           // magic, sequence number, size, offset, fragment number, count
constexpr uint32_t kMaxMessage = 1u << 28;  // LCM's largest message
constexpr std::size_t kMaxChannel = 63;     // LCM's longest channel name
constexpr std::size_t kMaxPartials = 64;    // large messages reassembled at once

inline uint32_t be32(const uint8_t* p) { return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | p[3]; }
inline uint16_t be16(const uint8_t* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }

inline int64_t nowUs() {
  timeval tv{};
  gettimeofday(&tv, nullptr);
  return int64_t{tv.tv_sec} * 1000000 + tv.tv_usec;
}

// "udpm://ADDR:PORT?key=value&..." -> address, port, recv_buf_size (0: the kernel's default).
inline bool parseUdpm(const std::string& url, in_addr* group, uint16_t* port_be, int* recv_buf_size) {
  const std::string scheme = "udpm://";
  if (url.rfind(scheme, 0) != 0) return false;
  std::string rest = url.substr(scheme.size());
  std::string query;
  if (const std::size_t q = rest.find('?'); q != std::string::npos) {
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
  }
  std::string address = rest.empty() ? "239.255.76.67" : rest;
  int port = 7667;
  if (const std::size_t colon = rest.find(':'); colon != std::string::npos) {
    address = rest.substr(0, colon);
    port = udpmPort(url);
    if (port < 0) return false;
  }
  if (inet_aton(address.c_str(), group) == 0) return false;
  *port_be = htons(static_cast<uint16_t>(port));
  *recv_buf_size = 0;
  for (std::size_t start = 0; start < query.size();) {
    const std::size_t end = std::min(query.find('&', start), query.size());
    const std::string item = query.substr(start, end - start);
    if (item.rfind("recv_buf_size=", 0) == 0) *recv_buf_size = std::atoi(item.c_str() + 14);
    start = end + 1;
  }
  return true;
}
}  // namespace group_receiver_detail
using namespace group_receiver_detail;

inline GroupReceiver::~GroupReceiver() {
  if (data_fd_ >= 0) close(data_fd_);
  if (bell_fd_ >= 0) close(bell_fd_);
}

inline int GroupReceiver::joinGroup(const in_addr& group, uint16_t port_be, int recv_buf_size, bool timestamps,
                             std::string* error) {
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    *error = std::string("socket: ") + std::strerror(errno);
    return -1;
  }
  const int one = 1;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr = group;
  addr.sin_port = port_be;
  ip_mreq mreq{};
  mreq.imr_multiaddr = group;
  mreq.imr_interface.s_addr = INADDR_ANY;
  const char* step = nullptr;
  if (setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one)) < 0) step = "SO_REUSEADDR";
  else if (recv_buf_size > 0 && setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &recv_buf_size, sizeof(recv_buf_size)) < 0)
    step = "SO_RCVBUF";
  else if (timestamps && setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof(one)) < 0) step = "SO_TIMESTAMP";
  else if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0) step = "bind";
  else if (setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof(mreq)) < 0) step = "IP_ADD_MEMBERSHIP";
  if (step != nullptr) {
    *error = std::string(step) + ": " + std::strerror(errno);
    close(fd);
    return -1;
  }
  return fd;
}

inline bool GroupReceiver::open(const std::string& url, std::string* error, bool bell) {
  in_addr group{};
  uint16_t port_be = 0;
  int recv_buf_size = 0;
  if (!parseUdpm(url, &group, &port_be, &recv_buf_size)) {
    *error = "not a udpm:// URL";
    return false;
  }
  // The bell first, passing nothing until setBell: no datagram can ring it before it is set.
  if (bell) {
    bell_fd_ = joinGroup(group, port_be, 0, false, error);
    if (bell_fd_ < 0 || !attachFilter(bell_fd_, {sock_filter{BPF_RET | BPF_K, 0, 0, 0}})) {
      if (error->empty()) *error = std::string("SO_ATTACH_FILTER: ") + std::strerror(errno);
      return false;
    }
  }
  data_fd_ = joinGroup(group, port_be, recv_buf_size, true, error);
  if (data_fd_ < 0) return false;
  buffers_.resize(static_cast<std::size_t>(kBatch) * kMaxDatagram);
  return true;
}

inline bool GroupReceiver::setBell(const std::vector<std::string>& channels, const ClockGate& gate) {
  return attachFilter(bell_fd_, lcmChannelFilter(channels, &gate));
}

inline void GroupReceiver::silenceBell() {
  char buf[64];
  while (recv(bell_fd_, buf, sizeof(buf), MSG_DONTWAIT) >= 0) {
  }
}

inline int GroupReceiver::drain(const Sink& sink) {
  mmsghdr msgs[kBatch];
  iovec iov[kBatch];
  sockaddr_in from[kBatch];
  alignas(cmsghdr) char control[kBatch][CMSG_SPACE(sizeof(timeval))];
  int total = 0;
  while (true) {
    for (int i = 0; i < kBatch; ++i) {
      iov[i] = iovec{buffers_.data() + static_cast<std::size_t>(i) * kMaxDatagram, kMaxDatagram};
      msgs[i].msg_hdr = msghdr{&from[i], sizeof(from[i]), &iov[i], 1, control[i], sizeof(control[i]), 0};
      msgs[i].msg_len = 0;
    }
    const int n = recvmmsg(data_fd_, msgs, kBatch, MSG_DONTWAIT, nullptr);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return total;
      if (errno == EINTR) continue;
      return -1;
    }
    for (int i = 0; i < n; ++i) {
      int64_t recv_utime = 0;
      for (cmsghdr* c = CMSG_FIRSTHDR(&msgs[i].msg_hdr); c != nullptr; c = CMSG_NXTHDR(&msgs[i].msg_hdr, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMP) {
          timeval tv{};
          std::memcpy(&tv, CMSG_DATA(c), sizeof(tv));
          recv_utime = int64_t{tv.tv_sec} * 1000000 + tv.tv_usec;
        }
      }
      datagram(from[i], static_cast<const uint8_t*>(iov[i].iov_base), static_cast<int>(msgs[i].msg_len),
               recv_utime != 0 ? recv_utime : nowUs(), sink);
    }
    total += n;
    if (n < kBatch) return total;
  }
}

inline uint32_t GroupReceiver::overflows() const {
  uint32_t info[SK_MEMINFO_VARS] = {};
  socklen_t len = sizeof(info);
  if (getsockopt(data_fd_, SOL_SOCKET, SO_MEMINFO, info, &len) < 0 || len <= SK_MEMINFO_DROPS * sizeof(uint32_t)) {
    return 0;
  }
  return info[SK_MEMINFO_DROPS];
}

inline void GroupReceiver::datagram(const sockaddr_in& from, const uint8_t* buf, int size, int64_t recv_utime,
                             const Sink& sink) {
  if (size < kShortHeader) return;
  const uint32_t magic = be32(buf);
  if (magic == kShortMagic) {
    const uint8_t* channel = buf + kShortHeader;
    const std::size_t len = strnlen(reinterpret_cast<const char*>(channel), static_cast<std::size_t>(size - kShortHeader));
    if (len == static_cast<std::size_t>(size - kShortHeader) || len > kMaxChannel) return;  // no NUL, or too long
    const int offset = kShortHeader + static_cast<int>(len) + 1;
    sink(std::string(reinterpret_cast<const char*>(channel), len), buf + offset, size - offset, recv_utime);
    return;
  }
  if (magic != kLongMagic || size < kLongHeader) return;
  const uint32_t seqno = be32(buf + 4), msg_size = be32(buf + 8), frag_offset = be32(buf + 12);
  const uint16_t frag_no = be16(buf + 16), frag_count = be16(buf + 18);
  if (msg_size > kMaxMessage || frag_count == 0) return;
  const Key key{from.sin_addr.s_addr, from.sin_port, seqno};
  auto it = partials_.find(key);
  if (it != partials_.end() && it->second.data.size() != msg_size) {  // a stale message under that key
    partials_.erase(it);
    it = partials_.end();
  }
  const uint8_t* data = buf + kLongHeader;
  int data_size = size - kLongHeader;
  std::string channel;
  if (frag_no == 0) {
    const std::size_t len = strnlen(reinterpret_cast<const char*>(data), static_cast<std::size_t>(data_size));
    if (len == static_cast<std::size_t>(data_size) || len > kMaxChannel) return;
    channel.assign(reinterpret_cast<const char*>(data), len);
    data += len + 1;
    data_size -= static_cast<int>(len) + 1;
  }
  if (it == partials_.end()) {
    if (partials_.size() >= kMaxPartials) partials_.erase(partials_.begin());  // LCM, too, keeps a few
    it = partials_.emplace(key, Partial{"", std::vector<uint8_t>(msg_size), frag_count, recv_utime}).first;
  }
  Partial& p = it->second;
  if (frag_no == 0) p.channel = channel;
  if (static_cast<uint64_t>(frag_offset) + static_cast<uint64_t>(data_size) > msg_size) {
    partials_.erase(it);
    return;
  }
  std::memcpy(p.data.data() + frag_offset, data, static_cast<std::size_t>(data_size));
  p.recv_utime = recv_utime;
  if (--p.remaining == 0) {
    const Partial done = std::move(p);
    partials_.erase(it);
    if (!done.channel.empty()) sink(done.channel, done.data.data(), static_cast<int>(done.data.size()), done.recv_utime);
  }
}

}  // namespace auvsim
