// Kernel socket filters over LCM datagrams (classic BPF, SO_ATTACH_FILTER), the C++ side of
// auvbus/socket_filter.py: on a UDP multicast bus every process receives every message, and a
// filter on its receive socket drops, in the kernel, those it does not read, so it is not woken
// for them. Header-only; used by the plant (its LCM socket: commands and acks) and the bus logger
// (its doorbell socket: the clocks it answers).
//
// The program reads LCM's short-message header (magic "LC02", a 32-bit sequence number, the
// channel, a NUL, the message) and passes a datagram whose channel is one of `channels`, or that
// is not a short LCM message (a fragment "LC03", or not LCM at all: LCM's to judge). With a
// ClockGate, a SIM_CLOCK of the gate's run passes only when it is the last ack's tick (sent
// again), at or past next_seq, the final tick, from a plant that does not honour next_seq, too
// short to be a clock, or (every_mask) one whose seq has those low bits clear; a clock of another
// run id always passes.
#pragma once

#include <dirent.h>
#include <linux/filter.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace auvsim {

struct ClockGate {
  std::string channel;       // the SIM_CLOCK channel (with the run's prefix)
  int64_t run_id = 0;
  int64_t last_ack_seq = -1;
  int64_t next_seq = 0;
  uint32_t every_mask = 0;   // nonzero: also pass the clocks with (seq & every_mask) == 0
};

namespace socket_filter {

constexpr uint32_t kAccept = 0xFFFFFFFFu;
constexpr uint32_t kUdpHeader = 8;     // a UDP socket's filter sees the datagram from its UDP header on
constexpr uint32_t kLcmHeader = 8;     // magic, sequence number; the channel follows
constexpr uint32_t kShortMagic = 0x4C433032;  // "LC02"
// sim_clock_t after its 8-byte fingerprint (lcmtypes/sim_clock_t.lcm): utime, seq, run_id,
// control_period_us (int64 each), mode (int8), realtime_factor (double), final_tick, honours_next_seq.
constexpr uint32_t kClockSeq = 8 + 8, kClockRunId = 8 + 16, kClockFinal = 8 + 41, kClockHonours = 8 + 42;
constexpr uint32_t kClockSize = 8 + 43;

// Instructions with forward jumps to named labels, resolved by assemble().
class Program {
 public:
  void op(uint16_t code, uint32_t k = 0, std::string jt = "", std::string jf = "") {
    code_.push_back({code, k, std::move(jt), std::move(jf)});
  }
  void label(const std::string& name) { labels_[name] = code_.size(); }
  std::vector<sock_filter> assemble() const {
    std::vector<sock_filter> out;
    for (std::size_t i = 0; i < code_.size(); ++i) {
      auto offset = [&](const std::string& target) -> uint8_t {
        if (target.empty()) return 0;
        const std::size_t to = labels_.at(target);
        if (to <= i || to - i - 1 > 255) throw std::runtime_error("socket filter: a jump out of reach");
        return static_cast<uint8_t>(to - i - 1);
      };
      out.push_back(sock_filter{code_[i].code, offset(code_[i].jt), offset(code_[i].jf), code_[i].k});
    }
    if (out.size() > BPF_MAXINSNS) throw std::runtime_error("socket filter: too many instructions");
    return out;
  }

 private:
  struct Op {
    uint16_t code;
    uint32_t k;
    std::string jt, jf;
  };
  std::vector<Op> code_;
  std::map<std::string, std::size_t> labels_;
};

inline void clockRules(Program& p, uint32_t data, const ClockGate& g) {
  const auto hi = [](int64_t v) { return static_cast<uint32_t>(static_cast<uint64_t>(v) >> 32); };
  const auto lo = [](int64_t v) { return static_cast<uint32_t>(static_cast<uint64_t>(v) & 0xFFFFFFFFu); };
  p.op(BPF_LD | BPF_W | BPF_LEN);
  p.op(BPF_JMP | BPF_JGE | BPF_K, data + kClockSize, "", "clock_accept");  // too short: the reader's to count
  p.op(BPF_LD | BPF_B | BPF_ABS, data + kClockFinal);
  p.op(BPF_JMP | BPF_JEQ | BPF_K, 0, "", "clock_accept");                  // the final tick
  p.op(BPF_LD | BPF_B | BPF_ABS, data + kClockHonours);
  p.op(BPF_JMP | BPF_JEQ | BPF_K, 0, "clock_accept", "");                  // every tick answered
  p.op(BPF_LD | BPF_W | BPF_ABS, data + kClockRunId);
  p.op(BPF_JMP | BPF_JEQ | BPF_K, hi(g.run_id), "", "clock_accept");       // another run's
  p.op(BPF_LD | BPF_W | BPF_ABS, data + kClockRunId + 4);
  p.op(BPF_JMP | BPF_JEQ | BPF_K, lo(g.run_id), "", "clock_accept");
  p.op(BPF_LD | BPF_W | BPF_ABS, data + kClockSeq);                        // seq >= 0: unsigned compares hold
  p.op(BPF_JMP | BPF_JGT | BPF_K, hi(g.next_seq), "clock_accept", "");
  p.op(BPF_JMP | BPF_JEQ | BPF_K, hi(g.next_seq), "", "clock_below");
  p.op(BPF_LD | BPF_W | BPF_ABS, data + kClockSeq + 4);
  p.op(BPF_JMP | BPF_JGE | BPF_K, lo(g.next_seq), "clock_accept", "");
  p.label("clock_below");  // before next_seq: the last ack's tick, and the every_mask ones
  if (g.every_mask != 0) {
    p.op(BPF_LD | BPF_W | BPF_ABS, data + kClockSeq + 4);
    p.op(BPF_JMP | BPF_JSET | BPF_K, g.every_mask, "", "clock_accept");
  }
  p.op(BPF_LD | BPF_W | BPF_ABS, data + kClockSeq);
  p.op(BPF_JMP | BPF_JEQ | BPF_K, hi(g.last_ack_seq), "", "clock_drop");
  p.op(BPF_LD | BPF_W | BPF_ABS, data + kClockSeq + 4);
  p.op(BPF_JMP | BPF_JEQ | BPF_K, lo(g.last_ack_seq), "clock_accept", "");
  p.label("clock_drop");
  p.op(BPF_RET | BPF_K, 0);
  p.label("clock_accept");
  p.op(BPF_RET | BPF_K, kAccept);
}

}  // namespace socket_filter

// The program passing `channels` (and SIM_CLOCK per `gate`, when given) of LCM datagrams.
inline std::vector<sock_filter> lcmChannelFilter(std::vector<std::string> channels, const ClockGate* gate = nullptr) {
  using namespace socket_filter;
  if (gate != nullptr) channels.push_back(gate->channel);
  std::sort(channels.begin(), channels.end());
  channels.erase(std::unique(channels.begin(), channels.end()), channels.end());
  Program p;
  p.op(BPF_LD | BPF_W | BPF_ABS, kUdpHeader);
  p.op(BPF_JMP | BPF_JEQ | BPF_K, kShortMagic, "magic_ok", "");
  p.op(BPF_RET | BPF_K, kAccept);  // not a short LCM message: LCM's to judge
  p.label("magic_ok");
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const std::string field = channels[c] + std::string(1, '\0');
    const std::string next = "next" + std::to_string(c);
    // Long enough to hold the name and its NUL (a load past the end would drop the datagram).
    p.op(BPF_LD | BPF_W | BPF_LEN);
    p.op(BPF_JMP | BPF_JGE | BPF_K, static_cast<uint32_t>(kUdpHeader + kLcmHeader + field.size()), "", next);
    // 4-byte words, then 2 and 1 bytes: nothing past the NUL is read.
    std::size_t off = 0;
    for (auto [size, width] : {std::pair<std::size_t, uint16_t>{4, BPF_W}, {2, BPF_H}, {1, BPF_B}}) {
      while (field.size() - off >= size) {
        uint32_t value = 0;
        for (std::size_t i = 0; i < size; ++i) value = (value << 8) | static_cast<unsigned char>(field[off + i]);
        p.op(BPF_LD | width | BPF_ABS, static_cast<uint32_t>(kUdpHeader + kLcmHeader + off));
        p.op(BPF_JMP | BPF_JEQ | BPF_K, value, "", next);
        off += size;
      }
    }
    if (gate != nullptr && channels[c] == gate->channel) {
      clockRules(p, static_cast<uint32_t>(kUdpHeader + kLcmHeader + field.size()), *gate);
    } else {
      p.op(BPF_RET | BPF_K, kAccept);
    }
    p.label(next);
  }
  p.op(BPF_RET | BPF_K, 0);
  return p.assemble();
}

// A channel name the program matches exactly: LCM reads a subscription as a regular expression.
inline bool plainChannel(const std::string& channel) {
  for (char ch : channel) {
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '/')) return false;
  }
  return !channel.empty();
}

// The UDP port of a udpm:// URL (LCM's default 7667); -1 for another provider.
inline int udpmPort(const std::string& url) {
  const std::string scheme = "udpm://";
  if (url.rfind(scheme, 0) != 0) return -1;
  std::string rest = url.substr(scheme.size());
  rest = rest.substr(0, rest.find('?'));
  const std::size_t colon = rest.find(':');
  if (colon == std::string::npos) return 7667;
  char* end = nullptr;
  const long port = std::strtol(rest.c_str() + colon + 1, &end, 10);
  return end != rest.c_str() + colon + 1 && *end == '\0' && port > 0 && port < 65536 ? static_cast<int>(port) : -1;
}

// This process's UDP sockets bound to `port` (LCM's receive sockets on that bus).
inline std::vector<int> socketsOnPort(int port) {
  std::vector<int> found;
  DIR* dir = opendir("/proc/self/fd");
  if (dir == nullptr) return found;
  while (dirent* e = readdir(dir)) {
    if (e->d_name[0] == '.') continue;
    const int fd = std::atoi(e->d_name);
    if (fd == dirfd(dir)) continue;
    int type = 0;
    socklen_t len = sizeof(type);
    sockaddr_in addr{};
    socklen_t addr_len = sizeof(addr);
    if (getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &len) == 0 && type == SOCK_DGRAM &&
        getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &addr_len) == 0 && addr.sin_family == AF_INET &&
        ntohs(addr.sin_port) == port) {
      found.push_back(fd);
    }
  }
  closedir(dir);
  return found;
}

inline bool attachFilter(int fd, std::vector<sock_filter> code) {
  sock_fprog prog{static_cast<unsigned short>(code.size()), code.data()};
  return setsockopt(fd, SOL_SOCKET, SO_ATTACH_FILTER, &prog, sizeof(prog)) == 0;
}

}  // namespace auvsim
