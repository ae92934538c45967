# netns.bash - "hosts" on one machine for the cross-host tests (issue 15): N network namespaces,
# each with a veth into one Linux bridge of their own, a private address, lo up and a route for
# multicast, so that LCM's udpm (ttl=1) goes from one namespace to another over a link, as it goes
# from one host to another on a LAN. Sourced by tests (with common.bash) and by scripts/bench.sh.
# shellcheck shell=bash
#
#   netns_up PREFIX N PORT   namespaces PREFIX-1 .. PREFIX-N on bridge PREFIX-br, addresses
#                            10.A.B.K/24 with A.B from PORT (the test's own port: parallel tests take
#                            different subnets); veth PREFIX-hK on the host side, eth0 inside;
#                            224.0.0.0/4 routed on eth0. PREFIX: up to 11 of [A-Za-z0-9_.],
#                            unique per test: put $$ at its end. Removes first what a killed earlier
#                            run left (the same PREFIX, or the same stem with a pid no longer alive).
#                            Returns 1 with the reason in NETNS_WHY (nothing left behind) when
#                            namespaces cannot be made here (not root, no ip, refused).
#   netns_need PREFIX N PORT WHAT   netns_up, or the test's skip of WHAT ("ok - WHAT # SKIP why")
#                            and the end of the test with status 77 (tests/run.sh: a skip); with
#                            CI=true as root, where they must be made, "not ok" and status 1
#   netns_exec K CMD...      CMD in the K-th namespace (ip netns exec), in the foreground
#   netns_spawn K LOG CMD... CMD in the K-th namespace in the background, its stdout and stderr
#                            into LOG; NETNS_PID is CMD's own pid (ip netns exec execs it), to
#                            signal and wait for (a function put in the background with & would
#                            be a subshell: its $! is the subshell's, and a kill stops there)
#   netns_addr K             the K-th namespace's address
#   netns_down               ends what runs in the namespaces (by pid, ip netns pids), removes
#                            them, their veths and the bridge; for an EXIT trap (idempotent)
NETNS_PREFIX="" NETNS_N=0 NETNS_SUBNET="" NETNS_WHY="" NETNS_PID=""

netns_subnet() {   # netns_subnet PORT: A.B of 10.A.B.0/24, A in 150..249
  echo "10.$((150 + ($1 / 256) % 100)).$(($1 % 256))"
}

netns_addr() { echo "$NETNS_SUBNET.$1"; }

netns_exec() {
  local k=$1; shift
  ip netns exec "$NETNS_PREFIX-$k" "$@"
}

netns_spawn() {
  local k=$1 log=$2; shift 2
  ip netns exec "$NETNS_PREFIX-$k" "$@" > "$log" 2>&1 &
  NETNS_PID=$!
}

# _netns_remove P: everything named P-K (namespaces), P-hK (veths) and P-br, and what runs inside
_netns_remove() {
  local p=$1 ns pids pid n link
  for ns in $(ip netns list 2>/dev/null | awk '{print $1}'); do
    [[ $ns =~ ^${p//./\\.}-[0-9]+$ ]] || continue
    pids=$(ip netns pids "$ns" 2>/dev/null)
    if [ -n "$pids" ]; then
      # shellcheck disable=SC2086
      kill -TERM $pids 2>/dev/null
      for ((n = 0; n < 30; n++)); do
        pids=$(ip netns pids "$ns" 2>/dev/null); [ -z "$pids" ] && break; sleep 0.1
      done
      for pid in $pids; do kill -KILL "$pid" 2>/dev/null; done
    fi
    ip netns del "$ns" 2>/dev/null
  done
  for link in $(ip -o link show 2>/dev/null | sed -n 's/^[0-9]*: \([^:@]*\)[:@].*/\1/p'); do
    [[ $link =~ ^${p//./\\.}-(h[0-9]+|br)$ ]] && ip link del "$link" 2>/dev/null
  done
}

# _netns_sweep PREFIX: a killed earlier run's leftovers: PREFIX itself, and when PREFIX ends with
# this shell's pid, every STEM<pid> whose pid is no longer a process
_netns_sweep() {
  local p=$1 stem names name pid
  _netns_remove "$p"
  case $p in *"$$") stem=${p%"$$"} ;; *) return 0 ;; esac
  [ -n "$stem" ] || return 0
  names=$( { ip netns list 2>/dev/null | awk '{print $1}'; ip -o link show 2>/dev/null |
    sed -n 's/^[0-9]*: \([^:@]*\)[:@].*/\1/p'; } |
    sed -n "s/^\(${stem//./\\.}[0-9][0-9]*\)-\(h\{0,1\}[0-9]*\|br\)$/\1/p" | sort -u)
  for name in $names; do
    pid=${name#"$stem"}
    [ -d "/proc/$pid" ] && continue
    _netns_remove "$name"
  done
}

netns_down() {
  [ -n "$NETNS_PREFIX" ] || return 0
  _netns_remove "$NETNS_PREFIX"
  NETNS_PREFIX="" NETNS_N=0
}

netns_up() {
  local prefix=$1 n=$2 port=$3 k ns err
  NETNS_WHY=""
  if ! [[ $prefix =~ ^[A-Za-z0-9_.]{1,11}$ ]] || ! [[ $n =~ ^[0-9]+$ ]] || [ "$n" -lt 1 ] || [ "$n" -gt 99 ] ||
    ! [[ $port =~ ^[0-9]+$ ]]; then
    NETNS_WHY="netns_up: bad arguments '$prefix' '$n' '$port' (want PREFIX of 1-11 [A-Za-z0-9_.], N in 1..99, PORT)"
    return 1
  fi
  [ "$(id -u)" = 0 ] || { NETNS_WHY="network namespaces need root (uid $(id -u))"; return 1; }
  command -v ip > /dev/null || { NETNS_WHY="no ip command (iproute2)"; return 1; }
  _netns_sweep "$prefix"
  NETNS_PREFIX=$prefix NETNS_N=$n NETNS_SUBNET=$(netns_subnet "$port")
  # a bridge without IGMP snooping: it floods multicast to every port, as a switch without a
  # querier may or may not (docs/multihost.md); the test is about the rig, not the switch
  if ! err=$(ip link add name "$prefix-br" type bridge mcast_snooping 0 2>&1) ||
    ! err=$(ip link set "$prefix-br" up 2>&1); then
    NETNS_WHY="cannot make a bridge: ip link add $prefix-br type bridge: ${err//$'\n'/ }"
    netns_down; return 1
  fi
  for ((k = 1; k <= n; k++)); do
    ns=$prefix-$k
    if ! err=$(ip netns add "$ns" 2>&1); then
      NETNS_WHY="ip netns add $ns failed: ${err//$'\n'/ }"
      netns_down; return 1
    fi
    if ! err=$( { ip link add "$prefix-h$k" type veth peer name eth0 netns "$ns" &&
      ip link set "$prefix-h$k" master "$prefix-br" && ip link set "$prefix-h$k" up &&
      ip -n "$ns" link set lo up && ip -n "$ns" addr add "$NETNS_SUBNET.$k/24" dev eth0 &&
      ip -n "$ns" link set eth0 up && ip -n "$ns" route add 224.0.0.0/4 dev eth0; } 2>&1); then
      NETNS_WHY="cannot wire namespace $ns (veth $prefix-h$k, $NETNS_SUBNET.$k/24, multicast route): ${err//$'\n'/ }"
      netns_down; return 1
    fi
  done
  return 0
}

netns_need() {
  local what=$4
  netns_up "$1" "$2" "$3" && return 0
  # CI runs as root: there the namespaces must be made, and a failure to is the test's failure
  if [ "${CI:-}" = true ] && [ "$(id -u)" = 0 ]; then
    echo "not ok - $what: CI as root must make network namespaces: $NETNS_WHY"
    exit 1
  fi
  echo "ok - $what # SKIP $NETNS_WHY"
  exit 77
}
