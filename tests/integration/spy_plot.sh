#!/usr/bin/env bash
# make spy's field plots open: under Xvfb, a real-time probe-r1 run publishes RIG_STATE, lcm-spy
# (scripts/spy.sh, as make spy starts it) shows and decodes it, and a plot of RIG_STATE.seq opens
# the way a person opens one: a double-click on the channel's row, a click on the field's row
# (real X input from SpyPlotAgent.java, a Java agent inside lcm-spy's JVM: it reads where to click
# from lcm-spy's windows and leaves the rest to lcm-spy's own mouse handlers). The chart is checked
# on a screenshot: a window titled "seq" whose pixels hold both axes and the trace in its colour,
# one line across the plot rising left to right as seq does. Without jchart2d the viewer cannot
# draw a numeric field (NoClassDefFoundError) and none of this passes. lcm-spy prints no error.
source "$(dirname "$0")/common.bash"
w=$(workdir spy_plot)
url=$(bus_url 7797)
types_jar=$here/build/rig_types.jar
what="lcm-spy plots a field of RIG_STATE"
for need in Xvfb java javac jar; do
  command -v $need > /dev/null || { skip "$what" "$need not found (scripts/install-deps.sh)"; finish; }
done
[ -f /usr/share/java/lcm.jar ] || { skip "$what" "/usr/share/java/lcm.jar missing (liblcm-java)"; finish; }
[ -f "$types_jar" ] || { skip "$what" "$types_jar missing (make test and make spy build it)"; finish; }

mkdir -p "$w/classes"
javac -nowarn -d "$w/classes" "$here/tests/integration/SpyPlotAgent.java" 2> "$w/javac.err" &&
  printf 'Premain-Class: SpyPlotAgent\n' > "$w/manifest.txt" &&
  jar cfm "$w/agent.jar" "$w/manifest.txt" -C "$w/classes" .
[ -s "$w/agent.jar" ] && ok "the agent builds" || { notok "the agent builds ($(head -1 "$w/javac.err"))"; finish; }

# a display of its own: Xvfb picks a free number and writes it to fd 3
Xvfb -displayfd 3 -screen 0 1280x1024x24 -nolisten tcp 3> "$w/display" 2> "$w/xvfb.err" &
xvfb=$!
rig=
trap 'kill $rig $xvfb 2> /dev/null' EXIT
for _ in $(seq 100); do [ -s "$w/display" ] && break; sleep 0.1; done
display=$(cat "$w/display")
[ -n "$display" ] && ok "Xvfb started (display :$display)" ||
  { notok "Xvfb started ($(head -1 "$w/xvfb.err"))"; finish; }

bash "$here/scripts/launch.sh" probe-r1 --lcm-url "$url" --duration 50 --out "$w/run" --no-logger \
  > "$w/launch.out" 2>&1 &
rig=$!
# the agent's steps share 40 s; it ends the JVM when done (0: the chart was seen)
DISPLAY=:$display LCM_DEFAULT_URL=$url JAVA_TOOL_OPTIONS="-javaagent:$w/agent.jar=$w,RIG_STATE,seq,200,40" \
  timeout 50 bash "$here/scripts/spy.sh" > "$w/spy.out" 2>&1
rc=$?
kill -TERM $rig 2> /dev/null
wait $rig
rig=

val() { sed -n "s/^$1=//p" "$w/agent.txt" 2> /dev/null | tail -1; }
sed -n 's/^at_\(.*\)=\(.*\)/\1 \2 s/p' "$w/agent.txt" 2> /dev/null | tr '\n' ',' | sed 's/^/# steps at: /; s/,$/\n/'
check "lcm-spy ran the agent to a chart (exit $rc, result $(val result), last step: $(val stage))" \
  test $rc = 0 -a "$(val result)" = chart
echo "# RIG_STATE in lcm-spy before the viewer opened: type $(val before_type), $(val before_num_msgs) messages," \
  "$(val before_hz) Hz, $(val before_undecodable) undecodable; at the end: $(val row_num_msgs), $(val row_hz) Hz," \
  "$(val row_undecodable) undecodable"
# lcm-spy 1.3.1 counts as undecodable the messages that arrive while a viewer opens (its
# ObjectPanel.setObject throws a NullPointerException until the panel is in its frame): the
# decoding is judged before the double-click
check "lcm-spy lists RIG_STATE decoded as state_t" test "$(val before_type)" = state_t
check "it decodes every RIG_STATE, seal and all (over $(val before_num_msgs) messages)" \
  test "$(val before_undecodable)" = 0 -a "$(val before_num_msgs)" -gt 100 2> /dev/null
check "a double-click on its row opened its viewer ($(val double_clicks) tries)" test -n "$(val field_clicks)"
check "a click on the field seq opened a chart window titled seq ($(val field_clicks) tries)" \
  test "$(val chart_title)" = seq
check "the chart's trace holds $(val trace_points) points (at least 200)" \
  test "$(val trace_points)" -ge 200 2> /dev/null
width=$(val width) height=$(val height)
echo "# screenshot $w/chart.png: ${width}x$height, longest dark runs $(val axis_row_run) across," \
  "$(val axis_column_run) down; trace #$(val trace_rgb): $(val trace_pixels) pixels in $(val trace_columns)" \
  "columns over $(val trace_span), correlation $(val trace_corr)"
check "the screenshot shows both axes (dark runs over half the chart's width and height)" \
  test "$(val axis_row_run)" -gt $((width / 2)) -a "$(val axis_column_run)" -gt $((height / 2)) 2> /dev/null
check "it shows the trace across the plot (its colour in over 40 % of the columns, spanning over half)" \
  test "$(val trace_columns)" -gt $((width * 2 / 5)) -a "$(val trace_span)" -gt $((width / 2)) 2> /dev/null
check "the trace rises left to right as seq does (height against column: correlation $(val trace_corr) < -0.95)" \
  awk -v c="$(val trace_corr)" 'BEGIN { exit !(c != "nan" && c + 0 < -0.95) }'
grep -E 'Error|Exception' "$w/spy.out" | head -3 | sed 's/^/# /'
check "lcm-spy printed no error" bash -c "! grep -qE 'Error|Exception' '$w/spy.out'"
finish
