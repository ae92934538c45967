// spy_plot.sh: drives lcm-spy from inside its own JVM (a Java agent, loaded through -javaagent in
// JAVA_TOOL_OPTIONS by the `scripts/spy.sh` that `make spy` runs) the way a person does, with
// real X input (java.awt.Robot, XTest): a double-click on the channel's row opens its viewer, a
// click on the field's row opens its chart. Reflection only finds where to click (the table's row,
// the field's row in lcm.spy.ObjectPanel); lcm-spy's own mouse handlers do the rest. Then a
// screenshot of the chart (Robot.createScreenCapture reads the X server's pixels) is saved and
// measured: the axes (long dark runs) and the trace (pixels of the trace's colour, one line across
// the plot). Writes KEY=VALUE lines to OUT/agent.txt, ends the JVM: 0 when the chart was seen.
//
//   -javaagent:spy_plot_agent.jar=OUT,CHANNEL,FIELD,MIN_POINTS,TIMEOUT_S
import java.awt.Color;
import java.awt.Component;
import java.awt.Container;
import java.awt.Frame;
import java.awt.Point;
import java.awt.Rectangle;
import java.awt.Robot;
import java.awt.Window;
import java.awt.event.InputEvent;
import java.awt.image.BufferedImage;
import java.io.File;
import java.io.PrintWriter;
import java.lang.instrument.Instrumentation;
import java.lang.reflect.Field;
import java.util.ArrayList;
import java.util.List;
import java.util.Map;
import java.util.concurrent.Callable;
import java.util.concurrent.atomic.AtomicReference;
import javax.imageio.ImageIO;
import javax.swing.JComponent;
import javax.swing.JFrame;
import javax.swing.JTable;
import javax.swing.SwingUtilities;

public class SpyPlotAgent {
    private final File out;
    private final String channel, field;
    private final int minPoints;
    private final long started = System.nanoTime(), deadline;
    private final List<String> report = new ArrayList<>();
    private Robot robot;

    private SpyPlotAgent(String args) {
        String[] a = args.split(",");
        out = new File(a[0]);
        channel = a[1];
        field = a[2];
        minPoints = Integer.parseInt(a[3]);
        deadline = System.nanoTime() + Long.parseLong(a[4]) * 1_000_000_000L;
    }

    public static void premain(String args, Instrumentation inst) {
        SpyPlotAgent agent = new SpyPlotAgent(args);
        Thread t = new Thread(agent::main, "spy-plot-agent");
        t.setDaemon(true);
        t.start();
    }

    private void main() {
        int rc = 1;
        try {
            robot = new Robot();
            rc = run() ? 0 : 1;
        } catch (Throwable e) {
            note("error", e.toString().replace('\n', ' '));
        }
        note("result", rc == 0 ? "chart" : "none");
        try (PrintWriter w = new PrintWriter(new File(out, "agent.txt"))) {
            for (String line : report) w.println(line);
        } catch (Exception e) {
            e.printStackTrace();
        }
        System.exit(rc == 0 ? 0 : 3);
    }

    private void note(String key, Object value) {
        report.add(key + "=" + value);
        if (key.equals("stage"))
            report.add(String.format("at_%s=%.1f", String.valueOf(value).replace(' ', '_'),
                    (System.nanoTime() - started) / 1e9));
    }

    private boolean run() throws Exception {
        note("stage", "spy window");
        JTable table = waitFor(() -> findIn(frames(f -> true), JTable.class));
        if (table == null) return false;

        // click once the channel list has stopped growing: a row that moves under the click opens another viewer
        note("stage", "channel row");
        Rectangle row = null;
        int rowsBefore = -1;
        for (long stable = 0; stable < 3 && !late();) {
            int rows = onEdt(table::getRowCount);
            stable = rows == rowsBefore ? stable + 1 : 0;
            rowsBefore = rows;
            row = onEdt(() -> rowOf(table, channel));
            Thread.sleep(500);
        }
        if (row == null) return false;
        note("channels", rowsBefore);
        noteRow(table, "before_");

        note("stage", "viewer");
        Object panel = null;
        for (int attempt = 1; panel == null && !late(); attempt++) {
            Point at = onEdt(() -> screenPoint(table, rowOf(table, channel)));
            if (at == null) return false;
            click(at, 2);
            note("double_clicks", attempt);
            panel = waitFor(() -> findObjectPanel(channel), 4);
        }
        if (panel == null) return false;

        note("stage", "field row");
        final Object objectPanel = panel;
        Point fieldAt = waitFor(() -> onEdt(() -> fieldPoint((Component) objectPanel, field)));
        if (fieldAt == null) return false;

        note("stage", "chart window");
        JFrame chartFrame = null;
        for (int attempt = 1; chartFrame == null && !late(); attempt++) {
            Point at = waitFor(() -> onEdt(() -> fieldPoint((Component) objectPanel, field)));
            if (at == null) return false;
            click(at, 1);
            note("field_clicks", attempt);
            chartFrame = waitFor(() -> frames(f -> f.getTitle().equals(field) && hasChart(f)).stream().findFirst()
                    .orElse(null), 4);
        }
        if (chartFrame == null) return false;
        note("chart_title", chartFrame.getTitle());

        note("stage", "chart points");
        final JFrame frame = chartFrame;
        Component chart = findIn(List.of(frame), chartClass());
        Object trace = onEdt(() -> firstTrace(chart));
        Integer points = waitFor(() -> {
            int n = onEdt(() -> (Integer) trace.getClass().getMethod("getSize").invoke(trace));
            return n >= minPoints ? n : null;
        });
        if (points == null) return false;
        note("trace_points", points);
        Color color = onEdt(() -> (Color) trace.getClass().getMethod("getColor").invoke(trace));
        note("trace_rgb", String.format("%06x", color.getRGB() & 0xffffff));

        note("stage", "screenshot");
        onEdt(() -> {
            frame.toFront();
            chart.repaint();
            return null;
        });
        // a repaint or two with the points in; not robot.waitForIdle(): at 1 kHz the event queue is never empty
        Thread.sleep(1000);
        Rectangle box = onEdt(() -> new Rectangle(chart.getLocationOnScreen(), chart.getSize()));
        BufferedImage shot = robot.createScreenCapture(box);
        ImageIO.write(shot, "png", new File(out, "chart.png"));
        note("chart_box", box.x + "," + box.y + "," + box.width + "x" + box.height);
        note("stage", "measure");
        measure(shot, color);
        note("stage", "screen");
        ImageIO.write(robot.createScreenCapture(onEdt(() -> frame.getGraphicsConfiguration().getBounds())), "png",
                new File(out, "screen.png"));
        note("stage", "row");
        noteRow(table, "row_");
        note("stage", "done");
        return true;
    }

    // the channel's row as lcm-spy shows it: type (decoded), count, rate, undecodable
    private void noteRow(JTable table, String prefix) throws Exception {
        onEdt(() -> {
            int at = table.rowAtPoint(rowOf(table, channel).getLocation());
            for (int c = 0; c < table.getColumnCount(); c++)
                note(prefix + table.getColumnName(c).toLowerCase().replaceAll("[^a-z0-9]+", "_"),
                        table.getValueAt(at, c));
            return null;
        });
    }

    // --- what the screenshot shows ------------------------------------------------------------------

    // axes: the longest runs of dark pixels, along a row and down a column; the trace: the columns
    // holding pixels of its colour, and how the mean height of those pixels follows the column (a
    // rising field gives a line rising left to right: a correlation near -1 in screen rows)
    private void measure(BufferedImage img, Color trace) {
        int w = img.getWidth(), h = img.getHeight();
        int longestRow = 0, longestColumn = 0;
        for (int y = 0; y < h; y++)
            for (int x = 0, run = 0; x < w; x++) {
                run = dark(img.getRGB(x, y)) ? run + 1 : 0;
                longestRow = Math.max(longestRow, run);
            }
        for (int x = 0; x < w; x++)
            for (int y = 0, run = 0; y < h; y++) {
                run = dark(img.getRGB(x, y)) ? run + 1 : 0;
                longestColumn = Math.max(longestColumn, run);
            }
        int columns = 0, first = -1, last = -1;
        double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
        long tracePixels = 0;
        for (int x = 0; x < w; x++) {
            int n = 0;
            long ysum = 0;
            for (int y = 0; y < h; y++)
                if (near(img.getRGB(x, y), trace)) {
                    n++;
                    ysum += y;
                }
            if (n == 0) continue;
            tracePixels += n;
            columns++;
            if (first < 0) first = x;
            last = x;
            double my = (double) ysum / n;
            sx += x;
            sy += my;
            sxx += (double) x * x;
            syy += my * my;
            sxy += x * my;
        }
        double cov = sxy - sx * sy / columns, vx = sxx - sx * sx / columns, vy = syy - sy * sy / columns;
        note("width", w);
        note("height", h);
        note("axis_row_run", longestRow);
        note("axis_column_run", longestColumn);
        note("trace_pixels", tracePixels);
        note("trace_columns", columns);
        note("trace_span", columns == 0 ? 0 : last - first + 1);
        note("trace_corr", columns < 2 || vx <= 0 || vy <= 0 ? "nan" : String.format("%.4f", cov / Math.sqrt(vx * vy)));
    }

    private static boolean dark(int rgb) {
        int r = (rgb >> 16) & 255, g = (rgb >> 8) & 255, b = rgb & 255;
        return r + g + b < 3 * 90;
    }

    private static boolean near(int rgb, Color c) {
        int r = (rgb >> 16) & 255, g = (rgb >> 8) & 255, b = rgb & 255;
        return Math.abs(r - c.getRed()) + Math.abs(g - c.getGreen()) + Math.abs(b - c.getBlue()) < 60;
    }

    // --- lcm-spy's windows --------------------------------------------------------------------------

    private static Class<? extends Component> chartClass() throws ClassNotFoundException {
        return Class.forName("info.monitorenter.gui.chart.Chart2D").asSubclass(Component.class);
    }

    private static boolean hasChart(JFrame f) {
        try {
            return findIn(List.of(f), chartClass()) != null;
        } catch (ClassNotFoundException e) {
            return false;
        }
    }

    private static Object firstTrace(Component chart) throws Exception {
        Iterable<?> traces = (Iterable<?>) chart.getClass().getMethod("getTraces").invoke(chart);
        return traces.iterator().next();
    }

    private Object findObjectPanel(String title) throws Exception {
        Class<?> panel = Class.forName("lcm.spy.ObjectPanel");
        return findIn(frames(f -> f.getTitle().equals(title)), panel);
    }

    private static Rectangle rowOf(JTable table, String value) {
        for (int r = 0; r < table.getRowCount(); r++)
            for (int c = 0; c < table.getColumnCount(); c++)
                if (value.equals(String.valueOf(table.getValueAt(r, c)))) return table.getCellRect(r, c, true);
        return null;
    }

    private static Point screenPoint(Component c, Rectangle r) {
        if (r == null || !c.isShowing()) return null;
        Point p = c.getLocationOnScreen();
        return new Point(p.x + r.x + r.width / 2, p.y + r.y + r.height / 2);
    }

    // where the field's row is drawn in the object panel (its sparkline's box, as lcm-spy hit-tests
    // it), when that is in view
    private static Point fieldPoint(Component panel, String name) throws Exception {
        if (!panel.isShowing()) return null;
        for (Object section : (List<?>) get(panel, "sections")) {
            Object spark = ((Map<?, ?>) get(section, "sparklines")).get(name);
            if (spark == null) continue;
            int xmin = (Integer) get(spark, "xmin"), ymin = (Integer) get(spark, "ymin");
            int ymax = (Integer) get(spark, "ymax");
            Point p = new Point(xmin + 20, (ymin + ymax) / 2);
            if (ymax <= ymin || !((JComponent) panel).getVisibleRect().contains(p)) return null;
            Point s = panel.getLocationOnScreen();
            return new Point(s.x + p.x, s.y + p.y);
        }
        return null;
    }

    private static Object get(Object o, String name) throws Exception {
        Field f = o.getClass().getDeclaredField(name);
        f.setAccessible(true);
        return f.get(o);
    }

    private List<JFrame> frames(java.util.function.Predicate<JFrame> which) throws Exception {
        return onEdt(() -> {
            List<JFrame> list = new ArrayList<>();
            for (Frame f : Frame.getFrames())
                if (f instanceof JFrame && f.isShowing() && which.test((JFrame) f)) list.add((JFrame) f);
            return list;
        });
    }

    @SuppressWarnings("unchecked")
    private static <T> T findIn(List<? extends Component> roots, Class<T> type) {
        for (Component c : roots) {
            if (type.isInstance(c) && c.isShowing()) return (T) c;
            if (c instanceof Container) {
                T found = findIn(List.of(((Container) c).getComponents()), type);
                if (found != null) return found;
            }
        }
        return null;
    }

    // --- input and waiting --------------------------------------------------------------------------

    private void click(Point at, int times) {
        robot.mouseMove(at.x, at.y);
        robot.delay(100);
        for (int i = 0; i < times; i++) {
            robot.mousePress(InputEvent.BUTTON1_DOWN_MASK);
            robot.mouseRelease(InputEvent.BUTTON1_DOWN_MASK);
        }
    }

    private boolean late() {
        return System.nanoTime() > deadline;
    }

    private <T> T waitFor(Callable<T> what) throws Exception {
        return waitFor(what, Long.MAX_VALUE / 2_000_000_000L);
    }

    private <T> T waitFor(Callable<T> what, long seconds) throws Exception {
        long until = Math.min(deadline, System.nanoTime() + seconds * 1_000_000_000L);
        while (true) {
            T v = what.call();
            if (v != null || System.nanoTime() > until) return v;
            Thread.sleep(100);
        }
    }

    private static <T> T onEdt(Callable<T> what) throws Exception {
        AtomicReference<T> value = new AtomicReference<>();
        AtomicReference<Exception> failure = new AtomicReference<>();
        SwingUtilities.invokeAndWait(() -> {
            try {
                value.set(what.call());
            } catch (Exception e) {
                failure.set(e);
            }
        });
        if (failure.get() != null) throw failure.get();
        return value.get();
    }
}
