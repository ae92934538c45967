/* overlay.cc - rig-overlay: the flexible arm's strain gauges drawn over a video of the arm.
 *
 *   rig-overlay --config config/flexarm.yaml [--set K=V]... --video arm.avi --log RUN/states.lcm
 *               --mapping arm.avi.mapping.yaml [--offset-ms MS | --auto-offset] --out annotated.avi
 *               [--snapshot T [--png FILE]] [--range-ue R[,R...]] [--strip-s S] [--tips FILE] [--progress]
 *   rig-overlay --config ... --video 0 --lcm-url URL --hub U,V --direction DEG --scale PX_PER_M --show
 *
 * Per frame, at log time t = t_video + offset (t_video = frame / fps, log time = seconds since the
 * log's first state; the state interpolated linearly between the two around t):
 *   - each gauge's strain as a bar with its value in microstrain, green below half the gauge's range,
 *     amber below 80 %, red above (--range-ue: one value for all gauges, or one per gauge);
 *   - a strip chart of the last --strip-s seconds (default 3) of every gauge;
 *   - the beam reconstructed from the gauges only, with the controller's own estimator
 *     (lib/laws/alpha.h alpha_estimate, initialised by law_init from the rig file exactly as the
 *     controller does): q_f from the strains, v(x) = phi(x)^T q_f with the model's shapes,
 *     foreshortened as the model's kinematics say, turned by the measured hub angle and drawn
 *     through the image mapping (cyan line, magenta tip disk, gauge squares in their colour);
 *   - hub angle, estimated tip deflection, video and log time, the offset.
 * The picture is the video frame with a panel of 300 px on its right (taller frames keep their
 * height; shorter ones are padded to 330 px): the arm's pixels keep the mapping's coordinates.
 *
 * The image mapping takes world metres on the table (X along the beam at theta = 0, Y 90 degrees
 * counter-clockwise seen from above) to pixels: either hub pixel, beam direction and scale
 * (--mapping FILE, the mapping: section rig-render writes, or --hub/--direction/--scale), or a
 * homography from four reference points (--homography "X,Y,U,V;X,Y,U,V;X,Y,U,V;X,Y,U,V").
 *
 * --auto-offset finds the offset from the start of motion: in the video, the first frame whose
 * beam region (the beam's initial pose, widened) differs from the first frame; in the log, the
 * first state at which the beam seen through the gauges has moved half a pixel. Motion began
 * between that frame and the one before it: the offset is taken at the middle, so it is within
 * half a frame plus the two detectors' difference (a few ms on rendered video).
 *
 * Live (no --log): the states come from the bus (--lcm-url), and each frame shows the newest
 * state plus --offset-ms (< 0: older states, for a camera that lags); a digit for --video is a
 * V4L2 camera index. Ends at the end of the video, or on Ctrl-C.
 *
 * Every output (video, PNG, --tips CSV) is written under a temporary name and renamed only when
 * the whole run succeeded. Exit 0 ok, 1 bad input or runtime failure (unreadable video, a log
 * without gauge data, times that do not overlap), 2 usage or configuration. */
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>
#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/freetype.hpp>
#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "video_common.hh"

extern "C" {
#include "rig/cli.h"
#include "core/config.h"
#include "laws/alpha.h"
#include "laws/law.h"
}

#define PROGRAM "rig-overlay"
#define PANEL_W 300
#define PANEL_MIN_H 330
#define FONT_PATH "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"

using video::fail;
using video::fixed;
using video::Mapping;
using video::number;

namespace
{

/* ---- the image mapping -------------------------------------------------------------------------- */

Mapping mapping_from_options(const cli_t *cli)
{
    const char *file = cli_extra(cli, "--mapping"), *hom = cli_extra(cli, "--homography");
    const char *hub = cli_extra(cli, "--hub"), *dir = cli_extra(cli, "--direction"), *sc = cli_extra(cli, "--scale");
    if (!!file + !!hom + !!(hub || dir || sc) != 1)
        fail(2, "give one image mapping: --mapping FILE, --hub U,V --direction DEG --scale PX_PER_M, or --homography");
    if (hom) {
        std::vector<cv::Point2f> world, image;
        const char *s = hom;
        for (int i = 0; i < 4; i++) {
            double x, y, u, v;
            int n = 0;
            if (sscanf(s, " %lf , %lf , %lf , %lf %n", &x, &y, &u, &v, &n) != 4 || (s[n] != (i < 3 ? ';' : '\0')))
                fail(2, "--homography %s: expected four X,Y,U,V points (metres, pixels) separated by ';'", hom);
            world.emplace_back((float)x, (float)y);
            image.emplace_back((float)u, (float)v);
            s += n + (i < 3);
        }
        cv::Mat h = cv::getPerspectiveTransform(world, image);
        if (h.empty() || !std::isfinite(cv::determinant(h)) || std::fabs(cv::determinant(h)) < 1e-12)
            fail(2, "--homography %s: the points do not define a mapping (three on a line?)", hom);
        return { cv::Matx33d(h) };
    }
    if (file) {
        struct {
            double hub_u, hub_v, direction_deg, scale;
        } m;
        static const config_field_t fields[] = {
            { "mapping.hub_u", CONFIG_DOUBLE, 0, 0, -1e6, 1e6, NULL },
            { "mapping.hub_v", CONFIG_DOUBLE, sizeof(double), 0, -1e6, 1e6, NULL },
            { "mapping.direction_deg", CONFIG_DOUBLE, 2 * sizeof(double), 0, -360, 360, "0" },
            { "mapping.pixels_per_metre", CONFIG_DOUBLE, 3 * sizeof(double), 0, 1e-3, 1e6, NULL },
        };
        char err[ERR_LEN];
        static config_doc_t doc;
        if (config_doc_read(&doc, file, NULL, 0, err) || config_load_section(&doc, "mapping", &m, fields, 4, err))
            fail(2, "--mapping: %s", err);
        return Mapping::simple(m.hub_u, m.hub_v, m.direction_deg, m.scale);
    }
    if (!hub || !sc) fail(2, "--hub U,V and --scale PX_PER_M go together (--direction defaults to 0)");
    double u, v;
    char tail;
    if (sscanf(hub, "%lf,%lf%c", &u, &v, &tail) != 2) fail(2, "--hub %s: expected U,V", hub);
    return Mapping::simple(u, v, dir ? number("--direction", dir, -360, 360) : 0, number("--scale", sc, 1e-3, 1e6));
}

/* ---- the gauges: states from a log or the bus ---------------------------------------------------- */

struct Sample {
    double t; /* s since the first state */
    double theta;
    double strain[FLEXARM_MAX_GAUGES];
};

struct Gauges {
    int ng = 0;
    int64_t t0 = 0;
    int64_t last_seq = -1;
    std::vector<Sample> s; /* in time order */

    void add(const msg_state_t &m)
    {
        if (s.empty()) t0 = m.utime;
        if (m.seq <= last_seq) return; /* a state republished in lockstep, or older */
        last_seq = m.seq;
        Sample x;
        x.t = (double)(m.utime - t0) * 1e-6;
        x.theta = m.position[0];
        for (int g = 0; g < ng; g++) x.strain[g] = m.strain[g];
        s.push_back(x);
    }
    double end() const { return s.empty() ? 0 : s.back().t; }
    /* The state at T, linear between the two around it; false outside the log. */
    bool at(double t, Sample *out) const
    {
        video::Between at;
        if (!video::between(s, t, &at)) return false;
        const Sample &a = s[at.a], &b = s[at.b];
        out->t = t;
        out->theta = a.theta + at.w * (b.theta - a.theta);
        for (int g = 0; g < ng; g++) out->strain[g] = a.strain[g] + at.w * (b.strain[g] - a.strain[g]);
        return true;
    }
};

void check_gauges(const msg_state_t &m, const char *where, int ng)
{
    if (m.num_strain == 0)
        fail(1, "%s: the states carry no strain-gauge data (num_strain = 0; is this a flexarm run?)", where);
    if (m.num_strain != ng || m.num_joints < 1)
        fail(1, "%s: the states have %d strains; the rig file's model has %d gauges", where, (int)m.num_strain, ng);
}

Gauges read_log(const char *path, const char *channel, int ng)
{
    Gauges g;
    g.ng = ng;
    long events = video::read_states(path, channel, [&](const msg_state_t &m) {
        check_gauges(m, path, ng);
        g.add(m);
    });
    if (events == 0) fail(1, "%s: no LCM events (not an LCM log?)", path);
    if (g.s.empty()) fail(1, "%s: no strain-gauge data: no %s message in its %ld events", path, channel, events);
    if (g.s.size() < 2) fail(1, "%s: one state only: no time range to draw", path);
    return g;
}

void on_state(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    Gauges *g = static_cast<Gauges *>(user);
    msg_state_t m;
    if (msg_state_decode(&m, rbuf->data, seal_strip(rbuf->data, (int)rbuf->data_size)))
        return; /* shown, not acted on */
    check_gauges(m, channel, g->ng);
    g->add(m);
}

/* ---- the beam as the gauges see it --------------------------------------------------------------- */

struct Beam {
    std::vector<cv::Point2d> px; /* VIDEO_BEAM_POINTS + 1 pixels, hub to tip */
    double tip_deflection;       /* estimated v(L), m */
};

Beam estimate_beam(const alpha_t *a, const flexarm_params_t *p, const Mapping &map, const Sample &s)
{
    double qf[FLEXARM_MAX_MODES];
    Beam b;
    b.tip_deflection = alpha_estimate(a, s.strain, a->ng, qf);
    for (const cv::Point2d &w : video::beam_world(p, s.theta, qf)) b.px.push_back(map.pixel(w));
    return b;
}

/* ---- drawing ----------------------------------------------------------------------------------- */

const cv::Scalar GREEN(60, 180, 60), AMBER(0, 170, 255), RED(40, 40, 230), CYAN(255, 255, 0), MAGENTA(255, 0, 255),
    WHITE(255, 255, 255), GREY(150, 150, 150), PANEL(40, 36, 32);
const cv::Scalar TRACE[FLEXARM_MAX_GAUGES] = { { 255, 200, 80 },  { 90, 220, 90 },  { 80, 160, 255 },
                                               { 230, 120, 230 }, { 0, 220, 220 },  { 200, 200, 200 },
                                               { 120, 120, 255 }, { 255, 120, 120 } };

cv::Scalar level_colour(double strain, double range)
{
    double r = std::fabs(strain) / range;
    return r < 0.5 ? GREEN : r < 0.8 ? AMBER : RED;
}

/* Text in DejaVu Sans when the font is there (it has the mu and epsilon), else Hershey with "ue". */
struct Text {
    cv::Ptr<cv::freetype::FreeType2> ft;
    Text()
    {
        if (access(FONT_PATH, R_OK) == 0) {
            try {
                ft = cv::freetype::createFreeType2();
                ft->loadFontData(FONT_PATH, 0);
            } catch (const cv::Exception &) {
                ft.release();
            }
        }
    }
    std::string micro() const { return ft ? "\xc2\xb5\xce\xb5" : "ue"; } /* µε */
    /* AT: the left end of the baseline, as cv::putText; FreeType2 places the top of the line there */
    void put(cv::Mat &img, const std::string &s, cv::Point at, int height, cv::Scalar colour) const
    {
        if (ft) ft->putText(img, s, at - cv::Point(0, height), height, colour, -1, cv::LINE_AA, false);
        else cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, height / 30.0, colour, 1, cv::LINE_AA);
    }
};


struct Look {
    int ng;
    double length;                       /* L, m */
    double range[FLEXARM_MAX_GAUGES];    /* microstrain */
    double position[FLEXARM_MAX_GAUGES]; /* m from the hub */
    double strip_s;
    double chart_ue; /* strip chart's scale: +- this, microstrain */
    double offset_ms;
    bool auto_offset;
};

/* The panel's layout (x from its left edge, y from the top); docs/tools.md repeats it for tests
 * that look at pixels: text rows at TEXT_Y + i TEXT_DY (baselines), gauge g's bar in rows
 * BARS_Y + g BAR_DY .. + BAR_H, zero at BAR_ZERO, full range at BAR_ZERO +- BAR_HALF. */
constexpr int TEXT_Y = 20, TEXT_DY = 20, BARS_Y = 112, BAR_DY = 22, BAR_H = 12, BAR_ZERO = 140, BAR_HALF = 80;

/* The colour code, then one bar per gauge: zero in the middle, the box is the gauge's range. */
void draw_bars(cv::Mat &panel, const Look &k, const Text &text, const Sample &s)
{
    char line[160];
    int x = 8;
    for (auto [word, colour] :
         { std::pair<const char *, cv::Scalar>{ "< 50 %", GREEN }, { "< 80 %", AMBER }, { ">= 80 % of range", RED } }) {
        text.put(panel, word, { x, TEXT_Y + 3 * TEXT_DY }, 13, colour);
        x += 58;
    }
    snprintf(line, sizeof line, "strain, %s; box = gauge range", text.micro().c_str());
    text.put(panel, line, { 8, BARS_Y - 6 }, 13, GREY);
    for (int g = 0; g < k.ng; g++) {
        int y = BARS_Y + g * BAR_DY;
        double ue = s.strain[g] * 1e6, r = std::max(-1.0, std::min(1.0, ue / k.range[g]));
        cv::Scalar colour = level_colour(ue, k.range[g]);
        snprintf(line, sizeof line, "g%d", g + 1);
        text.put(panel, line, { 8, y + BAR_H }, 14, TRACE[g]);
        cv::rectangle(panel, cv::Point(BAR_ZERO - BAR_HALF, y), cv::Point(BAR_ZERO + BAR_HALF, y + BAR_H), GREY, 1);
        int end = BAR_ZERO + (int)std::lround(r * BAR_HALF);
        if (end != BAR_ZERO)
            cv::rectangle(panel, cv::Point(std::min(BAR_ZERO, end), y + 1),
                          cv::Point(std::max(BAR_ZERO, end), y + BAR_H - 1), colour, cv::FILLED);
        cv::line(panel, cv::Point(BAR_ZERO, y - 2), cv::Point(BAR_ZERO, y + BAR_H + 2), WHITE, 1);
        snprintf(line, sizeof line, "%+.0f%s", ue, std::fabs(ue) > k.range[g] ? " over" : "");
        text.put(panel, line, { BAR_ZERO + BAR_HALF + 6, y + BAR_H }, 14, colour);
    }
}

/* The strip chart: the last strip_s seconds of every gauge, up to the time of S. */
void draw_strip_chart(cv::Mat &panel, const Look &k, const Text &text, const Gauges &gauges, const Sample &s)
{
    char line[160];
    int top = BARS_Y + k.ng * BAR_DY + 14, bottom = panel.rows - 22, x0 = 30, x1 = PANEL_W - 10;
    if (bottom - top < 40) return;
    double ymax = k.chart_ue, mid = (top + bottom) / 2.0, half = (bottom - top) / 2.0;
    cv::rectangle(panel, cv::Point(x0, top), cv::Point(x1, bottom), GREY, 1);
    cv::line(panel, cv::Point(x0, (int)mid), cv::Point(x1, (int)mid), cv::Scalar(90, 90, 90), 1);
    snprintf(line, sizeof line, "+%.0f", ymax);
    text.put(panel, line, { 2, top + 10 }, 11, GREY);
    snprintf(line, sizeof line, "-%.0f", ymax);
    text.put(panel, line, { 2, bottom }, 11, GREY);
    snprintf(line, sizeof line, "-%g s", k.strip_s);
    text.put(panel, line, { x0, bottom + 16 }, 12, GREY);
    snprintf(line, sizeof line, "now");
    text.put(panel, line, { x1 - 24, bottom + 16 }, 12, GREY);
    for (int g = 0; g < k.ng; g++) {
        std::vector<cv::Point> trace;
        for (int x = x0 + 1; x < x1; x++) {
            Sample h;
            if (!gauges.at(s.t - k.strip_s * (x1 - 1 - x) / (x1 - 2 - x0), &h)) continue;
            double y = mid - std::max(-1.0, std::min(1.0, h.strain[g] * 1e6 / ymax)) * half;
            trace.push_back(fixed({ (double)x, y }));
        }
        if (trace.size() > 1) cv::polylines(panel, trace, false, TRACE[g], 1, cv::LINE_AA, 4);
    }
}

/* The panel: the times and the offset, then (with gauge data at this time) hub angle and tip, the
 * bars and the strip chart. */
void draw_panel(cv::Mat &panel, const Look &k, const Text &text, const Gauges &gauges, bool have, const Sample &s,
                const Beam &beam, double t_video)
{
    panel.setTo(PANEL);
    char line[160];
    auto row = [&](int i, cv::Scalar colour) { text.put(panel, line, { 8, TEXT_Y + i * TEXT_DY }, 15, colour); };
    snprintf(line, sizeof line, "video %.3f s   log %.3f s", t_video, t_video + k.offset_ms / 1e3);
    row(0, WHITE);
    snprintf(line, sizeof line, "offset %+.0f ms%s", k.offset_ms, k.auto_offset ? " (found from the motion)" : "");
    row(1, GREY);
    if (!have) {
        snprintf(line, sizeof line, "no gauge data at this time");
        row(2, RED);
        return;
    }
    snprintf(line, sizeof line, "hub %.3f rad   tip %+.1f mm", s.theta, beam.tip_deflection * 1e3);
    row(2, WHITE);
    draw_bars(panel, k, text, s);
    draw_strip_chart(panel, k, text, gauges, s);
}

/* Over the arm: the beam the gauges see (cyan), the gauges in their level's colour, the tip. */
void draw_arm(cv::Mat &image, const Look &k, const Mapping &map, const Sample &s, const Beam &beam)
{
    cv::polylines(image, video::fixed_polyline(beam.px), false, CYAN, 2, cv::LINE_AA, 4);
    int half = std::max(2, (int)std::lround(0.008 * map.scale()));
    for (int g = 0; g < k.ng; g++) {
        cv::Point c = beam.px[(size_t)std::lround(k.position[g] / k.length * VIDEO_BEAM_POINTS)];
        cv::rectangle(image, c - cv::Point(half, half), c + cv::Point(half, half),
                      level_colour(s.strain[g] * 1e6, k.range[g]), cv::FILLED);
    }
    cv::circle(image, fixed(beam.px.back()), 4 * 16, MAGENTA, cv::FILLED, cv::LINE_AA, 4);
}

/* ---- the time offset from the start of motion ---------------------------------------------------- */

double find_offset(const char *video, double fps, const alpha_t *a, const flexarm_params_t *p, const Mapping &map,
                   const Gauges &gauges)
{
    /* the log: first state at which the beam seen through the gauges has moved half a pixel */
    Beam rest = estimate_beam(a, p, map, gauges.s[0]);
    double t_log = NAN;
    for (const Sample &s : gauges.s) {
        Beam b = estimate_beam(a, p, map, s);
        double moved = 0;
        for (size_t j = 0; j < b.px.size(); j++) moved = std::max(moved, cv::norm(b.px[j] - rest.px[j]));
        if (moved > 0.5) {
            t_log = s.t;
            break;
        }
    }
    if (std::isnan(t_log)) fail(1, "--auto-offset: the arm does not move in the log: no motion to align on");

    /* the video: first frame whose beam region (the resting beam, widened) differs from frame 0 */
    cv::VideoCapture cap(video, cv::CAP_FFMPEG); /* a file: FFmpeg only (see below) */
    cv::Mat frame, grey, first, diff;
    if (!cap.isOpened() || !cap.read(frame) || frame.empty()) fail(1, "%s: cannot read it as a video", video);
    cv::Mat mask = cv::Mat::zeros(frame.size(), CV_8UC1);
    int width = std::max(9, (int)std::lround(0.05 * map.scale()));
    cv::polylines(mask, video::fixed_polyline(rest.px), false, cv::Scalar(255), width, cv::LINE_8, 4);
    int area = cv::countNonZero(mask);
    if (area == 0) fail(1, "--auto-offset: the resting beam is outside the picture: check the image mapping");
    cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
    cv::GaussianBlur(grey, first, cv::Size(5, 5), 0);
    long moving = -1;
    for (long i = 1; moving < 0 && cap.read(frame); i++) {
        cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
        cv::GaussianBlur(grey, grey, cv::Size(5, 5), 0);
        cv::absdiff(grey, first, diff);
        diff.setTo(0, mask == 0);
        if (cv::countNonZero(diff > 25) > std::max(4, area / 1000)) moving = i;
    }
    if (moving < 0) fail(1, "--auto-offset: %s: nothing moves in the beam region (is the image mapping right?)", video);
    double offset = t_log - (moving - 0.5) / fps;
    fprintf(stderr, "%s: auto offset: motion from frame %ld (%.3f s) of the video, at %.3f s in the log: %+.1f ms%s\n",
            PROGRAM, moving, moving / fps, t_log, offset * 1e3,
            moving == 1 ? " (motion from the 2nd frame on: did the video start after the motion?)" : "");
    return offset * 1e3;
}

bool all_digits(const char *s)
{
    if (!*s) return false;
    for (; *s; s++)
        if (*s < '0' || *s > '9') return false;
    return true;
}

double wall_s()
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* ---- the command line ------------------------------------------------------------------------ */

struct Options {
    const char *video, *log_path, *out, *snap, *png, *tips;
    bool show, live; /* live: no --log, the states come from the bus */
};

void parse_command_line(int argc, char **argv, cli_t *cli, rig_config_t *cfg)
{
    static const char *const extra[] = {
        "--video=FILE",        "--log=FILE",     "--mapping=FILE", "--hub=U,V",  "--direction=DEG", "--scale=PX_PER_M",
        "--homography=POINTS", "--offset-ms=MS", "--auto-offset",  "--out=FILE", "--snapshot=T",    "--png=FILE",
        "--range-ue=R",        "--strip-s=S",    "--tips=FILE",    "--progress", "--show",          NULL
    };
    static const cli_spec_t spec = {
        PROGRAM, "Draws the strain gauges, and the beam they see, over a video of the flexible arm.", extra,
        "  --video FILE|N    the video (any format OpenCV reads), or V4L2 camera N (live)\n"
        "  --log FILE        the run's log (states.lcm or log.lcm); without it, the live bus (--lcm-url)\n"
        "  --mapping FILE    image mapping: the mapping: section rig-render writes (hub_u, hub_v,\n"
        "                    direction_deg, pixels_per_metre), or\n"
        "  --hub U,V --direction DEG --scale PX_PER_M   the same given here, or\n"
        "  --homography 'X,Y,U,V;...'  four table points (m) and their pixels\n"
        "  --offset-ms MS    log time = video time + MS (default 0; live: newest state + MS)\n"
        "  --auto-offset     find the offset from the start of motion in the video and the log\n"
        "  --out FILE        annotated video: .avi (MJPG) or .mp4 (mp4v)\n"
        "  --snapshot T      also write the frame at video time T s as a PNG (--png FILE, default\n"
        "                    --out's name with .png)\n"
        "  --range-ue R      gauge range, microstrain: one value, or one per gauge (R1,R2,...; default 1000)\n"
        "  --strip-s S       strip chart length, s (default 3)\n"
        "  --tips FILE       CSV per frame: log time, hub angle, estimated tip deflection and tip pixel\n"
        "  --progress        progress on stderr even when it is not a terminal\n"
        "  --show            show the frames in a window (live use)\n"
    };
    cli_parse(cli, &spec, argc, argv, cfg);
    /* OpenCV's backends each log their own failure to open a bad file: one message is ours */
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
}

/* The controller's own estimator, initialised from the rig file as the controller does. */
const alpha_t *init_estimator(const cli_t *cli, const rig_config_t *cfg, law_t *law)
{
    if (strcmp(cfg->model.model.kind, "flexarm"))
        fail(2, "%s: rig.model = %s: the strain-gauge overlay is for the flexarm", cli->config_path,
             cfg->model.model.kind);
    char err[ERR_LEN];
    if (law_init(law, cfg, "alpha", err)) fail(2, "%s", err);
    const alpha_t *alpha = alpha_of_law(law);
    if (alpha->ng < 1) fail(2, "%s: model.gauges = 0: no gauges to draw", cli->config_path);
    return alpha;
}

Options options_from(const cli_t *cli)
{
    Options o;
    o.video = cli_extra(cli, "--video");
    o.log_path = cli_extra(cli, "--log");
    o.out = cli_extra(cli, "--out");
    o.snap = cli_extra(cli, "--snapshot");
    o.png = cli_extra(cli, "--png");
    o.tips = cli_extra(cli, "--tips");
    o.show = cli_extra(cli, "--show");
    o.live = !o.log_path;
    if (!o.video) fail(2, "--video FILE (or a camera index) is required (see --help)");
    if (!o.out && !o.show && !o.snap && !o.tips)
        fail(2, "nothing to write: give --out FILE, --snapshot T, --tips FILE or --show");
    if (o.snap && !o.png && !o.out) fail(2, "--snapshot needs --png FILE or --out FILE");
    return o;
}

/* --range-ue R: one range for all NG gauges, or one per gauge (R1,R2,...), into RANGE. */
void parse_ranges(const char *r, int ng, double *range)
{
    std::vector<double> v;
    for (const char *s = r;;) {
        char *end;
        double x = strtod(s, &end);
        if (end == s || !(x > 0) || !std::isfinite(x))
            fail(2, "--range-ue %s: expected positive microstrain values", r);
        v.push_back(x);
        if (*end == '\0') break;
        if (*end != ',') fail(2, "--range-ue %s: expected R or R1,R2,...", r);
        s = end + 1;
    }
    if (v.size() != 1 && (int)v.size() != ng)
        fail(2, "--range-ue %s: %zu values for %d gauges (give one, or one per gauge)", r, v.size(), ng);
    for (int g = 0; g < ng; g++) range[g] = v.size() == 1 ? v[0] : v[g];
}

Look look_from_options(const cli_t *cli, int ng, const flexarm_params_t *p, bool live)
{
    Look look = {};
    look.ng = ng;
    look.length = p->beam_length;
    look.strip_s = cli_extra(cli, "--strip-s") ? number("--strip-s", cli_extra(cli, "--strip-s"), 0.1, 600) : 3;
    look.offset_ms = cli_extra(cli, "--offset-ms") ? number("--offset-ms", cli_extra(cli, "--offset-ms"), -1e9, 1e9)
                                                   : 0;
    look.auto_offset = cli_extra(cli, "--auto-offset");
    if (look.auto_offset && cli_extra(cli, "--offset-ms")) fail(2, "--offset-ms and --auto-offset: give one");
    if (look.auto_offset && live) fail(2, "--auto-offset needs a log (--log): live, give --offset-ms");
    for (int g = 0; g < look.ng; g++) {
        look.range[g] = 1000;
        look.position[g] = p->gauge_position[g];
    }
    if (const char *r = cli_extra(cli, "--range-ue")) parse_ranges(r, look.ng, look.range);
    /* the strip chart spans +- the largest range live; from a log, see fit_chart_to_log */
    look.chart_ue = *std::max_element(look.range, look.range + look.ng);
    return look;
}

/* From a log, the strip chart spans +- the largest strain in it (rounded up to 1, 2 or 5 x 10^n)
 * if that is less than the largest range, so small strains stay readable. */
void fit_chart_to_log(Look *look, const Gauges &gauges)
{
    double peak = 0;
    for (const Sample &x : gauges.s)
        for (int g = 0; g < look->ng; g++) peak = std::max(peak, std::fabs(x.strain[g]) * 1e6);
    double step = std::pow(10, std::floor(std::log10(std::max(peak, 1.0))));
    for (double m : { 1.0, 2.0, 5.0, 10.0 })
        if (m * step >= peak) {
            look->chart_ue = std::min(look->chart_ue, m * step);
            break;
        }
}

/* ---- the inputs: the video, and the states from the log or the bus -------------------------------- */

/* What a frame is drawn from. */
struct Scene {
    const alpha_t *alpha;
    const flexarm_params_t *p;
    Mapping map;
    Look look;
    lcm_t *lcm = NULL; /* live: the bus the states come from */
};

struct Input {
    cv::VideoCapture cap;
    cv::Mat frame; /* the first, then the current one */
    bool camera;
    double fps;
    long frames; /* -1: a camera */
};

void open_video(const char *video, Input *in)
{
    in->camera = all_digits(video);
    if (in->camera) in->cap.open(atoi(video), cv::CAP_V4L2);
    /* a file through FFmpeg only: CAP_ANY would also probe cameras (FireWire through libusb) */
    else if (access(video, R_OK) == 0) in->cap.open(video, cv::CAP_FFMPEG);
    if (!in->cap.isOpened() || !in->cap.read(in->frame) || in->frame.empty())
        fail(1, "%s: cannot read it as a video (%s)", video,
             in->camera            ? "no such V4L2 camera, or it is busy"
             : access(video, R_OK) ? strerror(errno)
                                   : "not a format OpenCV decodes");
    in->fps = in->cap.get(cv::CAP_PROP_FPS);
    if (!(in->fps > 0 && in->fps < 1000)) {
        if (!in->camera) fail(1, "%s: the video gives no frame rate", video);
        in->fps = 30;
    }
    in->frames = in->camera ? -1 : (long)in->cap.get(cv::CAP_PROP_FRAME_COUNT);
}

/* The offset, found from the motion with --auto-offset, and the video's log times checked to
 * overlap the log's. */
void align_with_log(Scene *sc, const Options &o, const Input &in, const Gauges &gauges)
{
    Look &look = sc->look;
    if (look.auto_offset) look.offset_ms = find_offset(o.video, in.fps, sc->alpha, sc->p, sc->map, gauges);
    double first = look.offset_ms / 1e3, last = first + (in.frames > 0 ? in.frames - 1 : 0) / in.fps;
    if (last < 0 || first > gauges.end())
        fail(1,
             "%s (%ld frames at %g fps: log time %.3f..%.3f s with offset %+.0f ms) and %s (0..%.3f s) do not "
             "overlap in time",
             o.video, in.frames, in.fps, first, last, look.offset_ms, o.log_path, gauges.end());
}

lcm_t *open_bus(const cli_t *cli, const char *channel, Gauges *gauges)
{
    cli_catch_signals();
    char err[ERR_LEN];
    lcm_t *lcm = bus_open(bus_url(cli->lcm_url), err);
    if (!lcm) fail(1, "%s", err);
    lcm_subscribe(lcm, channel, on_state, gauges);
    return lcm;
}

/* Live: the states that came meanwhile, those the strip chart no longer needs dropped. Returns the
 * log time to show: the newest state's plus the offset. */
double take_live_states(const Scene &sc, Gauges *gauges)
{
    while (bus_handle(sc.lcm, 0) > 0) {}
    if (!gauges->s.empty()) { /* keep what the strip chart needs */
        double keep = gauges->end() - sc.look.strip_s - 1;
        auto first = std::lower_bound(gauges->s.begin(), gauges->s.end(), keep,
                                      [](const Sample &a, double v) { return a.t < v; });
        if (first - gauges->s.begin() > 1000) gauges->s.erase(gauges->s.begin(), first);
    }
    return std::min(gauges->end(), gauges->end() + sc.look.offset_ms / 1e3);
}

/* ---- the outputs ------------------------------------------------------------------------------ */

struct Outputs {
    const char *out = NULL, *tips = NULL;
    bool show = false;
    long snap_frame = -1; /* the frame of --snapshot */
    std::string png_path, png_tmp;
    cv::VideoWriter writer;
    FILE *tips_file = NULL;
};

/* The outputs of O, of frames of SIZE at FPS, under their temporary names. */
void open_outputs(const Options &o, const Input &in, cv::Size size, Outputs *w)
{
    w->out = o.out;
    w->tips = o.tips;
    w->show = o.show;
    w->snap_frame = o.snap ? std::lround(number("--snapshot", o.snap, 0, 1e7) * in.fps) : -1;
    if (o.snap && in.frames > 0 && w->snap_frame >= in.frames)
        fail(1, "--snapshot %s: after the video's last frame (%.3f s)", o.snap, (in.frames - 1) / in.fps);
    if (o.out) video::open_video_writer(w->writer, o.out, in.fps, size);
    if (o.snap) {
        w->png_path = o.png ? o.png : std::string(o.out).substr(0, std::string(o.out).find_last_of('.')) + ".png";
        w->png_tmp = video::begin_output(w->png_path);
    }
    if (o.tips) {
        w->tips_file = video::create_text(o.tips);
        fputs(video::TIPS_CSV_HEADER, w->tips_file);
    }
}

/* What frame I shows: the gauges at its log time, and the beam they see. */
struct Shown {
    long i;
    double t_video, t_log;
    bool have; /* gauge data at t_log */
    Sample s;
    Beam beam;
};

/* FRAME with the arm drawn over it, and the panel on its right, into CANVAS. */
void compose(cv::Mat &canvas, const cv::Mat &frame, const Scene &sc, const Text &text, const Gauges &gauges,
             const Shown &f)
{
    int width = canvas.cols - PANEL_W, height = canvas.rows;
    canvas.setTo(PANEL);
    frame.copyTo(canvas(cv::Rect(0, 0, frame.cols, frame.rows)));
    cv::Mat image = canvas(cv::Rect(0, 0, width, height)), panel = canvas(cv::Rect(width, 0, PANEL_W, height));
    if (f.have) draw_arm(image, sc.look, sc.map, f.s, f.beam);
    draw_panel(panel, sc.look, text, gauges, f.have, f.s, f.beam, f.t_video);
}

/* CANVAS to the outputs: the video, the snapshot if this is its frame, the tips row. */
void write_frame(Outputs *w, const cv::Mat &canvas, const Shown &f)
{
    if (w->out) w->writer.write(canvas);
    if (f.i == w->snap_frame) {
        if (!cv::imwrite(w->png_tmp, canvas)) fail(1, "%s: cannot write the PNG", w->png_path.c_str());
    }
    if (w->tips_file) {
        if (f.have)
            fprintf(w->tips_file, "%ld,%.6f,%.6f,%.9g,%.9g,%.4f,%.4f\n", f.i, f.t_video, f.t_log, f.s.theta,
                    f.beam.tip_deflection, f.beam.px.back().x, f.beam.px.back().y);
        else fprintf(w->tips_file, "%ld,%.6f,%.6f,,,,\n", f.i, f.t_video, f.t_log);
    }
}

/* "frame I/FRAMES" on stderr, twice a second at most and at the last frame: on one line that is
 * rewritten on a terminal, a line each otherwise. */
void report_progress(long i, long frames, double *last_report)
{
    double now = wall_s();
    if (frames > 0 && (now - *last_report > 0.5 || i == frames)) {
        *last_report = now;
        if (isatty(2))
            fprintf(stderr, "\r%s: frame %ld/%ld (%ld %%)%s", PROGRAM, i, frames, 100 * i / frames,
                    i == frames ? "\n" : "");
        else fprintf(stderr, "%s: frame %ld/%ld (%ld %%)\n", PROGRAM, i, frames, 100 * i / frames);
    }
}

/* Every frame of IN drawn and written to W, until the video ends (live: or Ctrl-C; shown: or Esc).
 * Returns the number of frames; *DRAWN: those with gauge data. */
long draw_frames(const Scene &sc, Gauges *gauges, Input *in, Outputs *w, cv::Size size, bool progress, long *drawn)
{
    Text text;
    bool live = sc.lcm != NULL;
    double last_report = 0, started = wall_s();
    long i = 0;
    *drawn = 0;
    cv::Mat canvas(size, CV_8UC3);
    do {
        Shown f = {};
        f.i = i;
        f.t_video = i / in->fps;
        f.t_log = live ? take_live_states(sc, gauges) : f.t_video + sc.look.offset_ms / 1e3;
        f.have = gauges->at(f.t_log, &f.s);
        if (f.have) f.beam = estimate_beam(sc.alpha, sc.p, sc.map, f.s);
        compose(canvas, in->frame, sc, text, *gauges, f);
        *drawn += f.have;
        write_frame(w, canvas, f);
        if (w->show) {
            cv::imshow(PROGRAM, canvas);
            if (cv::waitKey(1) == 27) break;
        }
        if (live && !in->camera) { /* a file played live: at its own pace */
            double wait = started + (i + 1) / in->fps - wall_s();
            if (wait > 0) usleep((useconds_t)(wait * 1e6));
        }
        i++;
        if (progress) report_progress(i, in->frames, &last_report);
    } while (!(live && cli_stopping()) && in->cap.read(in->frame) && !in->frame.empty());
    return i;
}

/* After the last of FRAMES frames: what was asked for is there, and the outputs take their names. */
void finish_outputs(Outputs *w, const Options &o, long frames, long drawn, double fps)
{
    if (o.snap && frames <= w->snap_frame)
        fail(1, "--snapshot %s: after the video's last frame (%.3f s)", o.snap, (frames - 1) / fps);
    if (drawn == 0) fail(1, "%s: no frame had gauge data at its time", o.video);
    w->writer.release();
    if (w->tips_file) video::close_text(w->tips_file, o.tips);
    if (o.out) video::commit_output(o.out);
    if (o.snap) video::commit_output(w->png_path);
    if (o.tips) video::commit_output(o.tips);
}

}   // namespace

int main(int argc, char **argv)
{
    video::program = PROGRAM;
    static rig_config_t cfg;
    static law_t law;
    cli_t cli;
    parse_command_line(argc, argv, &cli, &cfg);
    Scene sc;
    sc.alpha = init_estimator(&cli, &cfg, &law);
    sc.p = &cfg.model.p.flexarm;
    const Options o = options_from(&cli);
    sc.map = mapping_from_options(&cli);
    sc.look = look_from_options(&cli, sc.alpha->ng, sc.p, o.live);

    /* the inputs, all checked before any output exists */
    char channel[BUS_CHANNEL_LEN];
    bus_channel(channel, cfg.channel_prefix, "RIG_STATE");
    Gauges gauges;
    gauges.ng = sc.look.ng;
    if (!o.live) {
        gauges = read_log(o.log_path, channel, sc.look.ng);
        fit_chart_to_log(&sc.look, gauges);
    }
    Input in;
    open_video(o.video, &in);
    if (!o.live) align_with_log(&sc, o, in, gauges);
    else sc.lcm = open_bus(&cli, channel, &gauges);

    /* the picture: the video frame, the panel on its right */
    cv::Size size(in.frame.cols + PANEL_W, std::max(in.frame.rows, PANEL_MIN_H));
    Outputs w;
    open_outputs(o, in, size, &w);
    long drawn, frames = draw_frames(sc, &gauges, &in, &w, size, isatty(2) || cli_extra(&cli, "--progress"), &drawn);
    finish_outputs(&w, o, frames, drawn, in.fps);
    if (sc.lcm) lcm_destroy(sc.lcm);
    fprintf(stderr, "%s: %ld frames (%d x %d), %ld with gauge data, offset %+.1f ms%s%s%s\n", PROGRAM, frames,
            size.width, size.height, drawn, sc.look.offset_ms, o.out ? "; wrote " : "", o.out ? o.out : "",
            o.snap ? (" and " + w.png_path).c_str() : "");
    return 0;
}
