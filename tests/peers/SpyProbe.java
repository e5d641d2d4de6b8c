// A Java agent that reports what lcm-spy shows, for tests/tests/lcm_spy.rs.
//
// Loaded into the lcm-spy JVM with `-javaagent:spyprobe.jar=OUT_FILE` (scripts/lcm-spy passes
// $JAVA_OPTS to java), it does not change lcm-spy: a daemon thread, every 250 ms, reads on
// the Swing event thread
//   - every visible window: title and bounds on the screen;
//   - every JTable: column names, the text of every cell as the table shows it, and the
//     on-screen rectangle of each row (so a test can double-click one with xdotool);
// and, through reflection into lcm.spy.Spy (1.3.1: table model -> Spy.channelList ->
// ChannelData), for each channel the class lcm-spy picked by fingerprint, the counts, and the
// last message it decoded, field by field;
// then writes it all as one JSON object to OUT_FILE (write to OUT_FILE.tmp, rename).
// No dependency beyond the JDK: compile with `javac -d DIR SpyProbe.java` and jar it with a
// manifest holding `Premain-Class: SpyProbe`.

import java.awt.Component;
import java.awt.Container;
import java.awt.Point;
import java.awt.Rectangle;
import java.awt.Window;
import java.io.File;
import java.io.FileOutputStream;
import java.io.OutputStreamWriter;
import java.io.Writer;
import java.lang.instrument.Instrumentation;
import java.lang.reflect.Array;
import java.lang.reflect.Field;
import java.lang.reflect.Modifier;
import java.nio.charset.StandardCharsets;
import java.util.ArrayList;
import java.util.List;
import javax.swing.JTable;
import javax.swing.SwingUtilities;
import javax.swing.table.TableModel;

public class SpyProbe {
    public static void premain(String arg, Instrumentation inst) {
        final File out = new File(arg == null || arg.isEmpty() ? "spyprobe.json" : arg);
        Thread t = new Thread(() -> {
            long n = 0;
            while (true) {
                try {
                    Thread.sleep(250);
                    final StringBuilder sb = new StringBuilder();
                    final long snapshot = ++n;
                    SwingUtilities.invokeAndWait(() -> snapshot(sb, snapshot));
                    File tmp = new File(out.getPath() + ".tmp");
                    try (Writer w = new OutputStreamWriter(new FileOutputStream(tmp), StandardCharsets.UTF_8)) {
                        w.write(sb.toString());
                    }
                    if (!tmp.renameTo(out)) {
                        System.err.println("SpyProbe: cannot rename " + tmp + " to " + out);
                    }
                } catch (InterruptedException e) {
                    return;
                } catch (Throwable e) {
                    System.err.println("SpyProbe: " + e);
                }
            }
        }, "SpyProbe");
        t.setDaemon(true);
        t.start();
    }

    static void snapshot(StringBuilder sb, long n) {
        sb.append("{\"snapshot\":").append(n).append(",\"windows\":[");
        List<JTable> tables = new ArrayList<>();
        boolean first = true;
        for (Window w : Window.getWindows()) {
            if (!w.isShowing()) continue;
            if (!first) sb.append(',');
            first = false;
            String title = w instanceof java.awt.Frame ? ((java.awt.Frame) w).getTitle() : "";
            Point p = w.getLocationOnScreen();
            sb.append("{\"title\":");
            str(sb, title);
            sb.append(",\"x\":").append(p.x).append(",\"y\":").append(p.y)
              .append(",\"width\":").append(w.getWidth()).append(",\"height\":").append(w.getHeight())
              .append('}');
            findTables(w, tables);
        }
        sb.append("],\"tables\":[");
        first = true;
        for (JTable t : tables) {
            if (!first) sb.append(',');
            first = false;
            table(sb, t);
        }
        sb.append("],\"channels\":");
        channels(sb, tables);
        sb.append("}\n");
    }

    static void findTables(Container c, List<JTable> out) {
        for (Component k : c.getComponents()) {
            if (k instanceof JTable && k.isShowing()) out.add((JTable) k);
            if (k instanceof Container) findTables((Container) k, out);
        }
    }

    static void table(StringBuilder sb, JTable t) {
        sb.append("{\"columns\":[");
        for (int c = 0; c < t.getColumnCount(); c++) {
            if (c > 0) sb.append(',');
            str(sb, t.getColumnName(c));
        }
        sb.append("],\"rows\":[");
        Point origin = t.getLocationOnScreen();
        for (int r = 0; r < t.getRowCount(); r++) {
            if (r > 0) sb.append(',');
            Rectangle rect = t.getCellRect(r, 0, true);
            sb.append("{\"x\":").append(origin.x + rect.x).append(",\"y\":").append(origin.y + rect.y)
              .append(",\"width\":").append(t.getWidth()).append(",\"height\":").append(rect.height)
              .append(",\"cells\":[");
            for (int c = 0; c < t.getColumnCount(); c++) {
                if (c > 0) sb.append(',');
                Object v = t.getValueAt(r, c);
                str(sb, v == null ? "" : v.toString());
            }
            sb.append("]}");
        }
        sb.append("]}");
    }

    // lcm.spy.Spy internals (1.3.1): JTable model is a lcm.util.TableSorter around the inner
    // class Spy$ChannelTableModel, whose this$0 is the Spy; Spy.channelList holds the
    // lcm.spy.ChannelData (public fields name, cls, nreceived, nerrors, last).
    static void channels(StringBuilder sb, List<JTable> tables) {
        try {
            Object spy = null;
            for (JTable t : tables) {
                TableModel m = t.getModel();
                try {
                    m = (TableModel) m.getClass().getMethod("getTableModel").invoke(m);
                } catch (NoSuchMethodException e) {
                    // not a TableSorter
                }
                for (Class<?> k = m.getClass(); k != null && spy == null; k = k.getSuperclass()) {
                    for (Field f : k.getDeclaredFields()) {
                        if (f.getName().startsWith("this$") && f.getType().getName().equals("lcm.spy.Spy")) {
                            f.setAccessible(true);
                            spy = f.get(m);
                        }
                    }
                }
                if (spy != null) break;
            }
            if (spy == null) {
                sb.append("null");
                return;
            }
            Field lf = spy.getClass().getDeclaredField("channelList");
            lf.setAccessible(true);
            List<?> list = (List<?>) lf.get(spy);
            Object[] cds;
            synchronized (list) {
                cds = list.toArray();
            }
            sb.append('[');
            boolean first = true;
            for (Object cd : cds) {
                if (!first) sb.append(',');
                first = false;
                Class<?> k = cd.getClass();
                Class<?> cls = (Class<?>) k.getField("cls").get(cd);
                sb.append("{\"name\":");
                str(sb, (String) k.getField("name").get(cd));
                sb.append(",\"class\":");
                str(sb, cls == null ? null : cls.getName());
                sb.append(",\"nreceived\":").append(k.getField("nreceived").get(cd));
                sb.append(",\"nerrors\":").append(k.getField("nerrors").get(cd));
                sb.append(",\"last\":");
                value(sb, k.getField("last").get(cd), 0);
                sb.append('}');
            }
            sb.append(']');
        } catch (Throwable e) {
            sb.append("{\"error\":");
            str(sb, e.toString());
            sb.append('}');
        }
    }

    // An LCM message as JSON: public instance fields, arrays, strings, numbers.
    static void value(StringBuilder sb, Object v, int depth) throws IllegalAccessException {
        if (v == null) {
            sb.append("null");
        } else if (depth > 12) {
            sb.append("\"...\"");
        } else if (v instanceof String) {
            str(sb, (String) v);
        } else if (v instanceof Boolean) {
            sb.append(v);
        } else if (v instanceof Character) {
            str(sb, v.toString());
        } else if (v instanceof Double || v instanceof Float) {
            double d = ((Number) v).doubleValue();
            if (Double.isNaN(d) || Double.isInfinite(d)) str(sb, v.toString());
            else sb.append(v);
        } else if (v instanceof Number) {
            sb.append(v);
        } else if (v.getClass().isArray()) {
            sb.append('[');
            int n = Array.getLength(v);
            for (int i = 0; i < n && i < 1000; i++) {
                if (i > 0) sb.append(',');
                value(sb, Array.get(v, i), depth + 1);
            }
            sb.append(']');
        } else {
            sb.append('{');
            boolean first = true;
            for (Field f : v.getClass().getFields()) {
                int mod = f.getModifiers();
                if (Modifier.isStatic(mod)) continue;
                if (!first) sb.append(',');
                first = false;
                str(sb, f.getName());
                sb.append(':');
                value(sb, f.get(v), depth + 1);
            }
            sb.append('}');
        }
    }

    static void str(StringBuilder sb, String s) {
        if (s == null) {
            sb.append("null");
            return;
        }
        sb.append('"');
        for (int i = 0; i < s.length(); i++) {
            char c = s.charAt(i);
            switch (c) {
                case '"': sb.append("\\\""); break;
                case '\\': sb.append("\\\\"); break;
                case '\n': sb.append("\\n"); break;
                case '\r': sb.append("\\r"); break;
                case '\t': sb.append("\\t"); break;
                default:
                    if (c < 0x20) sb.append(String.format("\\u%04x", (int) c));
                    else sb.append(c);
            }
        }
        sb.append('"');
    }
}
