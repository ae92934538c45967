#!/usr/bin/env bash
# make spy: lcm-spy with the rig's types. Debian's /usr/bin/lcm-spy passes -Xincgc, which the
# JVMs Debian 12 ships (17) refuse, and ignores CLASSPATH; so start lcm.spy.Spy directly with
# the rig's jar on the class path (lcm-spy finds types in the jars of the class path). Its field
# plots (a click on a numeric field in a channel's viewer) are jchart2d charts: Debian's
# libjchart2d-java. Only jchart2d.jar goes on the class path: the two jars it needs (jide-oss,
# xmlgraphics-commons) come through its manifest's Class-Path, out of lcm-spy's type search, which
# loads every class of the class path's jars and prints an error for each of theirs that cannot link.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
jar=$here/build/rig_types.jar
java_dir=/usr/share/java
lcm_jar=$java_dir/lcm.jar
chart_jar=$java_dir/jchart2d.jar
[ -f "$jar" ] || { echo "spy: $jar missing: run 'make spy'" >&2; exit 1; }
[ -f "$lcm_jar" ] || { echo "spy: $lcm_jar missing: install liblcm-java (scripts/install-deps.sh)" >&2; exit 1; }
command -v java >/dev/null || { echo "spy: java not found: install default-jre (scripts/install-deps.sh)" >&2; exit 1; }
cp=$lcm_jar:$jar
if [ -f "$chart_jar" ]; then cp=$cp:$chart_jar; else
  echo "spy: $chart_jar missing: field plots will not open; install libjchart2d-java (scripts/install-deps.sh)" >&2
fi
unset CLASSPATH   # lcm-spy searches it too: each jar twice
exec java -Djava.net.preferIPv4Stack=true -cp "$cp" lcm.spy.Spy --lcm-url="${LCM_DEFAULT_URL:-udpm://239.255.76.67:7667?ttl=0}" "$@"
