#!/usr/bin/env bash
# lcm-spy reads sealed messages (lib/core/seal.h: the seal is a trailer after the encoding):
# lcm-spy finds a message's class by its fingerprint and builds it with the generated Java
# constructor from a DataInput, which reads the fields and stops, leaving the seal unread. Here
# the same path (javac on lcm-gen's Java, lcm.jar) decodes every RIG_STATE and RIG_STATUS of a
# short authenticated run's log, seal included, and its fields are compared with Python's
# decoding of the same bytes without the seal.
source "$(dirname "$0")/common.bash"
w=$(workdir spy_sealed)
if ! command -v javac >/dev/null || [ ! -f /usr/share/java/lcm.jar ]; then
  skip "lcm-spy reads sealed messages" "javac or /usr/share/java/lcm.jar missing (scripts/install-deps.sh)"
  finish
fi
head -c 32 /dev/urandom > "$w/bus.key"; chmod 600 "$w/bus.key"
bash "$here/scripts/launch.sh" probe-r1 --lockstep --duration 0.5 --out "$w/run" --lcm-url "$(bus_url 7795)" \
  --set "bus.auth_key=$w/bus.key" --set controller.start_enabled=true > "$w/launch.out" 2>&1
check "an authenticated lockstep run (exit $?)" test -s "$w/run/log.lcm"
# one file a message, seal included, and Python's fields of it
python3 - "$w" "$here/build/gen/python" <<'PY'
import struct, sys
w = sys.argv[1]; sys.path.insert(0, sys.argv[2])
from rig.state_t import state_t
from rig.status_t import status_t
blob, at, n, out = open(f"{w}/run/log.lcm", "rb").read(), 0, 0, open(f"{w}/python.txt", "w")
while at + 28 <= len(blob):
    _, _, _, clen, dlen = struct.unpack_from(">IqqII", blob, at)
    channel, data = blob[at + 28:at + 28 + clen], blob[at + 28 + clen:at + 28 + clen + dlen]
    at += 28 + clen + dlen
    if channel not in (b"RIG_STATE", b"RIG_STATUS") or data[-65:-61] != b"HRS1": continue
    open(f"{w}/msg{n:05d}.bin", "wb").write(data)
    m = (state_t if channel == b"RIG_STATE" else status_t).decode(data[:-65])
    out.write(f"{channel.decode()} {m.utime} {m.seq} {m.num_refused} {m.second_source!r}\n")
    n += 1
PY
cat > "$w/Spy.java" <<'JAVA'
import java.io.*;
import java.nio.file.*;
import lcm.lcm.LCMDataInputStream;
public class Spy {   // lcm-spy's path: fingerprint -> class, then new T(DataInput)
    public static void main(String[] args) throws Exception {
        PrintWriter out = new PrintWriter(new FileWriter(args[0] + "/java.txt"));
        File[] files = new File(args[0]).listFiles((d, name) -> name.endsWith(".bin"));
        java.util.Arrays.sort(files);
        for (File f : files) {
            byte[] data = Files.readAllBytes(f.toPath());
            LCMDataInputStream in = new LCMDataInputStream(data, 0, data.length);
            long fingerprint = in.readLong();
            in.reset();
            if (fingerprint == rig.state_t.LCM_FINGERPRINT) {
                rig.state_t m = new rig.state_t((DataInput) in);
                out.printf("RIG_STATE %d %d %d '%s'%n", m.utime, m.seq, m.num_refused, m.second_source);
            } else {
                rig.status_t m = new rig.status_t((DataInput) in);
                out.printf("RIG_STATUS %d %d %d '%s'%n", m.utime, m.seq, m.num_refused, m.second_source);
            }
        }
        out.close();
    }
}
JAVA
mkdir -p "$w/classes"
javac -nowarn -cp /usr/share/java/lcm.jar -d "$w/classes" $(find "$here/build/gen/java" -name '*.java') "$w/Spy.java" \
  2> "$w/javac.err"
java -cp "/usr/share/java/lcm.jar:$w/classes" Spy "$w" 2> "$w/java.err"
n=$(wc -l < "$w/python.txt")
echo "# $n sealed RIG_STATE and RIG_STATUS messages; first: $(head -1 "$w/java.txt")"
check "lcm-spy's decoding of all $n sealed messages gives Python's fields of them without the seal" \
  bash -c "[ $n -gt 400 ] && cmp -s '$w/python.txt' '$w/java.txt'"
finish
