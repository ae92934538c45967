#!/usr/bin/env bash
# make spy: lcm-spy with the rig's types. Debian's /usr/bin/lcm-spy passes -Xincgc, which the
# JVMs Debian 12 ships (17) refuse, and ignores CLASSPATH; so start lcm.spy.Spy directly with
# the rig's jar on the class path (lcm-spy finds types in the jars of CLASSPATH).
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
jar=$here/build/rig_types.jar
lcm_jar=/usr/share/java/lcm.jar
[ -f "$jar" ] || { echo "spy: $jar missing: run 'make spy'" >&2; exit 1; }
[ -f "$lcm_jar" ] || { echo "spy: $lcm_jar missing: install liblcm-java (scripts/install-deps.sh)" >&2; exit 1; }
command -v java >/dev/null || { echo "spy: java not found: install default-jre (scripts/install-deps.sh)" >&2; exit 1; }
cp=$lcm_jar:$jar
[ -f /usr/share/java/jchart2d.jar ] && cp=$cp:/usr/share/java/jchart2d.jar
export CLASSPATH=$cp
exec java -Djava.net.preferIPv4Stack=true -cp "$cp" lcm.spy.Spy --lcm-url="${LCM_DEFAULT_URL:-udpm://239.255.76.67:7667?ttl=0}" "$@"
