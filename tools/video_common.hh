/* video_common.hh - what the video tools (rig-render, rig-overlay) share: the one-line error that
 * leaves no partial output, option numbers and pixels, outputs written under a temporary name (the
 * video, the text files, the tip CSV's header), the image mapping (world metres on the table <->
 * pixels), the beam's points from its modal coordinates, and the states of an LCM log. Header-only:
 * every folder tools/NAME/ is a program of its own (the Makefile compiles them with -Itools), so a
 * shared .cc there would need a folder of its own.
 *
 * A tool sets video::program first thing in main(). */
#ifndef HILRIG_VIDEO_COMMON_HH
#define HILRIG_VIDEO_COMMON_HH

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

extern "C" {
#include "core/bus.h"
#include "core/logread.h"
#include "sim/models/flexarm.h"
#include "core/msg.h"
#include "core/err.h"
}

namespace video
{

#define VIDEO_BEAM_POINTS 64 /* segments of a drawn beam, hub to tip */

inline const char *program = "rig-video"; /* for the messages */
inline std::vector<std::string> partial;  /* temporary outputs: fail() removes them */

/* One line "program: message" on stderr, the temporary outputs removed, exit CODE (1 runtime,
 * 2 usage or configuration). */
[[noreturn]] inline void fail(int code, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
inline void fail(int code, const char *fmt, ...)
{
    for (const std::string &f : partial) remove(f.c_str());
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "%s: ", program);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    exit(code);
}

/* The number S of option OPT, in [LO, HI], or a usage error. */
inline double number(const char *opt, const char *s, double lo, double hi)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || end == s || *end || !(v >= lo && v <= hi))
        fail(2, "%s %s: expected a number in [%g, %g]", opt, s, lo, hi);
    return v;
}

/* ---- outputs: written as NAME.tmp.EXT, renamed when the whole run succeeded --------------------- */

/* "NAME.tmp.EXT" beside NAME.EXT: the extension stays, so a video writer picks the same container. */
inline std::string temp_name(const std::string &path)
{
    size_t dot = path.find_last_of('.'), slash = path.find_last_of('/');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + ".tmp";
    return path.substr(0, dot) + ".tmp" + path.substr(dot);
}

/* The temporary name of output PATH, from now on removed if the run fails. */
inline std::string begin_output(const std::string &path)
{
    partial.push_back(temp_name(path));
    return partial.back();
}

/* PATH's temporary file renamed to PATH. */
inline void commit_output(const std::string &path)
{
    std::string tmp = temp_name(path);
    if (rename(tmp.c_str(), path.c_str()))
        fail(1, "%s: cannot rename from %s: %s", path.c_str(), tmp.c_str(), strerror(errno));
}

/* The codec for a video named PATH: MJPG in .avi (OpenCV's own writer, always there), mp4v in
 * .mp4 (FFmpeg); another name is a usage error. */
inline int video_fourcc(const std::string &path)
{
    std::string ext = path.size() > 4 ? path.substr(path.size() - 4) : "";
    if (ext == ".avi") return cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
    if (ext == ".mp4") return cv::VideoWriter::fourcc('m', 'p', '4', 'v');
    fail(2, "--out %s: the name must end in .avi (MJPG) or .mp4", path.c_str());
}

/* A video being written to PATH (under its temporary name) at FPS frames of SIZE, into WRITER. */
inline void open_video_writer(cv::VideoWriter &writer, const std::string &path, double fps, cv::Size size)
{
    int fourcc = video_fourcc(path);
    if (!writer.open(begin_output(path), cv::CAP_ANY, fourcc, fps, size) || !writer.isOpened())
        fail(1, "%s: OpenCV cannot write this video (no encoder for it?)", path.c_str());
    writer.set(cv::VIDEOWRITER_PROP_QUALITY, 95);
}

/* A text output PATH (under its temporary name), open for writing. */
inline FILE *create_text(const std::string &path)
{
    FILE *f = fopen(begin_output(path).c_str(), "w");
    if (!f) fail(1, "%s: cannot create: %s", path.c_str(), strerror(errno));
    return f;
}

/* The text output F of PATH closed; what did not reach the disk is a failure. */
inline void close_text(FILE *f, const std::string &path)
{
    if (fclose(f)) fail(1, "%s: write failed", path.c_str());
}

/* The header of the per-frame tip CSV both tools write (rig-render's OUT.csv, the true tip;
 * rig-overlay --tips, the gauges' tip): the tests compare them row by row. */
inline const char TIPS_CSV_HEADER[] = "frame,t_video,t_log,theta,tip_deflection,tip_u,tip_v\n";

/* The pixel "U,V" S of option OPT, or a usage error. */
inline cv::Point2d pixel_option(const char *opt, const char *s)
{
    double u, v;
    char tail;
    if (sscanf(s, "%lf,%lf%c", &u, &v, &tail) != 2) fail(2, "%s %s: expected U,V", opt, s);
    return { u, v };
}

/* ---- the image mapping --------------------------------------------------------------------------- */

/* World: metres on the table, X along the beam at theta = 0, Y 90 degrees counter-clockwise seen
 * from above (theta grows towards Y). Pixel centres at integer coordinates. */
struct Mapping {
    cv::Matx33d h; /* world (X, Y, 1) -> pixel (u w, v w, w) */

    /* Hub pixel (U0, V0), image direction D of theta = 0 (degrees counter-clockwise from +u),
     * S pixels per metre: u = u0 + s (X cos d - Y sin d), v = v0 - s (X sin d + Y cos d), a camera
     * above looking down (counter-clockwise on the table stays counter-clockwise in the picture). */
    static Mapping simple(double u0, double v0, double direction_deg, double s)
    {
        double d = direction_deg * M_PI / 180, c = std::cos(d), sn = std::sin(d);
        return { cv::Matx33d(s * c, -s * sn, u0, -s * sn, -s * c, v0, 0, 0, 1) };
    }
    cv::Point2d pixel(cv::Point2d w) const
    {
        cv::Vec3d p = h * cv::Vec3d(w.x, w.y, 1);
        return { p[0] / p[2], p[1] / p[2] };
    }
    /* pixels per metre near the hub (for the sizes of drawn things) */
    double scale() const { return cv::norm(pixel({ 0.01, 0 }) - pixel({ 0, 0 })) / 0.01; }
};

/* A pixel in the 4-bit fixed point (shift 4) that OpenCV's anti-aliased drawing takes. */
inline cv::Point fixed(cv::Point2d p) { return { (int)std::lround(p.x * 16), (int)std::lround(p.y * 16) }; }

/* The pixels PX in that fixed point, for a polyline. */
inline std::vector<cv::Point> fixed_polyline(const std::vector<cv::Point2d> &px)
{
    std::vector<cv::Point> out;
    for (const cv::Point2d &p : px) out.push_back(fixed(p));
    return out;
}

/* ---- the beam ------------------------------------------------------------------------------------ */

/* VIDEO_BEAM_POINTS + 1 world points (m), hub to tip, of the beam at hub angle THETA with flexible
 * coordinates QF: v(x) = phi(x)^T q_f with the model's shapes, and the inextensible beam's
 * second-order kinematics: the point x sits at (x - 1/2 int_0^x v'^2 ds, v(x)) in the hub frame
 * (flexarm.md §2.1; trapezoid rule), turned by theta. */
inline std::vector<cv::Point2d> beam_world(const flexarm_params_t *p, double theta, const double *qf)
{
    std::vector<cv::Point2d> pts(VIDEO_BEAM_POINTS + 1);
    double c = std::cos(theta), s = std::sin(theta), L = p->beam_length, shortening = 0, prev_slope2 = 0;
    for (int j = 0; j <= VIDEO_BEAM_POINTS; j++) {
        double x = L * j / VIDEO_BEAM_POINTS, v, dv;
        flexarm_deflection(p, qf, x, &v, &dv, NULL);
        if (j > 0) shortening += 0.25 * (prev_slope2 + dv * dv) * (L / VIDEO_BEAM_POINTS);
        prev_slope2 = dv * dv;
        double a = x - shortening;
        pts[j] = { a * c - v * s, a * s + v * c };
    }
    return pts;
}

/* ---- states -------------------------------------------------------------------------------------- */

/* Every state on CHANNEL of the LCM log PATH, once and in order (lockstep republishes a state
 * while it waits; an older seq is passed over), to ON_STATE; a damaged log is said where it
 * stops, and its states before that are used. Returns the log's number of events. */
inline long read_states(const char *path, const char *channel, const std::function<void(const msg_state_t &)> &on_state)
{
    char err[ERR_LEN];
    logread_t *log = logread_open(path, err);
    if (!log) fail(1, "%s", err);
    int64_t last_seq = INT64_MIN;
    logread_event_t ev;
    while (logread_next(log, &ev) == 1) {
        if (strcmp(ev.channel, channel) == 0) {
            msg_state_t s;
            if (msg_state_decode(&s, ev.data, ev.datalen))
                fail(1, "%s: event %lld on %s does not decode as rig_state_t", path, (long long)ev.eventnum, channel);
            if (s.seq > last_seq) {
                last_seq = s.seq;
                on_state(s);
            }
        }
    }
    if (logread_damaged(log)) fprintf(stderr, "%s: %s\n", program, logread_damage(log, err));
    long events = (long)logread_events(log);
    logread_close(log);
    return events;
}

/* Where T falls among samples S in time order (member t): S[A] and S[B] around it, the value
 * there S[A] + W (S[B] - S[A]) (A = B at the first sample). False when T is outside S's times. */
struct Between {
    size_t a = 0, b = 0;
    double w = 0;
};
template <class Sample> bool between(const std::vector<Sample> &s, double t, Between *at)
{
    if (s.empty() || !(t >= s.front().t && t <= s.back().t)) return false;
    size_t b = std::lower_bound(s.begin(), s.end(), t, [](const Sample &x, double v) { return x.t < v; }) - s.begin();
    size_t a = b == 0 ? 0 : b - 1;
    *at = { a, b, a == b ? 0 : (t - s[a].t) / (s[b].t - s[a].t) };
    return true;
}

}   // namespace video

#endif
