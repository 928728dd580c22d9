#!/usr/bin/env bash
# Two test hosts on this machine: network namespaces joined by a veth pair, multicast routed
# over the link only (no other interface exists in them). Usage:
#   two_hosts.sh up NAME_A NAME_B | two_hosts.sh down NAME_A NAME_B
set -euo pipefail
action=$1 a=$2 b=$3
if [ "$action" = up ]; then
  ip netns add "$a"
  ip netns add "$b"
  ip link add "$a-eth" type veth peer name "$b-eth"
  ip link set "$a-eth" netns "$a"
  ip link set "$b-eth" netns "$b"
  for ns in "$a" "$b"; do ip -n "$ns" link set lo up; done
  ip -n "$a" addr add 10.213.77.1/30 dev "$a-eth"
  ip -n "$b" addr add 10.213.77.2/30 dev "$b-eth"
  for ns in "$a" "$b"; do
    ip -n "$ns" link set "$ns-eth" up
    ip -n "$ns" link set "$ns-eth" multicast on
    ip -n "$ns" route add 224.0.0.0/4 dev "$ns-eth"
  done
else
  ip netns del "$a" 2>/dev/null || true
  ip netns del "$b" 2>/dev/null || true
fi
