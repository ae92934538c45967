/* render.cc - rig-render: a synthetic top view of a flexarm run, drawn from the simulator's true
 * state, so the strain-gauge overlay (rig-overlay) can be shown and tested without a camera.
 *
 *   rig-render --config config/flexarm.yaml [--set K=V]... --log RUN/states.lcm --out arm.avi
 *              [--fps 30] [--size 640x480] [--start-ms 0] [--duration S]
 *              [--scale PX_PER_M] [--hub U,V] [--direction DEG]
 *
 * The true beam shape. RIG_STATE carries the hub angle, the gauges' strain and the tip deflection
 * v(L), not the modal coordinates q_f, so the renderer re-runs the plant's own simulation: the
 * model of the rig file, integrated by lib/sim.h with the plant's tolerances, from the model's x0,
 * holding each tick the torque the log says was applied (state k+1's `applied`) and the force
 * state k reports. In lockstep this is the plant's computation call for call; every state is
 * checked against the log (hub angle and tip deflection) and a difference over 1e-9 stops the
 * render: the log came from another configuration, or from a real-time run, where a command
 * switches the torque within a tick. The beam is then v(x) = phi(x)^T q_f with the model's shapes,
 * foreshortened as the model's second-order kinematics say: the point x of the beam sits at
 * (x - 1/2 int_0^x v'^2, v(x)) in the hub frame (flexarm.md §2.1).
 *
 * The picture: a table seen from above (a textured background with a 10 cm grid, so motion and
 * scale are visible), the hub, the beam with its gauges, and a red payload marker at the tip.
 * Frame i shows log time start + i / fps (log time: seconds since the log's first state), with the
 * state interpolated linearly between the two states around it; before the first state or after
 * the last it holds them.
 *
 * Image mapping (written to OUT.mapping.yaml, read by rig-overlay --mapping): world X along the
 * beam at theta = 0, Y 90 degrees counter-clockwise seen from above (theta grows towards Y);
 *   u = hub_u + s (X cos d - Y sin d),   v = hub_v - s (X sin d + Y cos d)
 * with d = direction_deg, s = pixels_per_metre, pixel centres at integer coordinates. By default
 * the scale and hub are chosen so the whole run fits the frame with a margin, d = 0 (the arm
 * starts pointing right). OUT.csv has one row per frame with the true tip pixel.
 *
 * The video is written as OUT.tmp.EXT and renamed on success: MJPG in AVI for .avi (OpenCV's own
 * writer, always there), mp4v in MP4 for .mp4 (FFmpeg). Exit 0 ok, 1 runtime failure, 2 usage. */
#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

extern "C" {
#include "bus.h"
#include "cli.h"
#include "msg.h"
#include "sim.h"
}

#define PROGRAM "rig-render"
#define BEAM_POINTS 64          /* segments of the drawn beam */
#define RESIM_TOLERANCE 1e-9    /* rad and m: replaying a lockstep log is exact to round-off */

namespace {

struct Sample {                 /* one state of the log, and the re-simulated true state */
    double t;                   /* s since the first state */
    double x[MODEL_MAX_X];
};

struct Mapping {
    double hub_u, hub_v, direction_deg, scale;
    cv::Point2d pixel(double X, double Y) const
    {
        double d = direction_deg * M_PI / 180, c = std::cos(d), s = std::sin(d);
        return { hub_u + scale * (X * c - Y * s), hub_v - scale * (X * s + Y * c) };
    }
};

std::string partial;   /* a file being written: removed if we fail */

[[noreturn]] void fail(int code, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void fail(int code, const char *fmt, ...)
{
    if (!partial.empty()) remove(partial.c_str());
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "%s: ", PROGRAM);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    exit(code);
}

double number(const char *opt, const char *s, double lo, double hi)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || end == s || *end || !(v >= lo && v <= hi))
        fail(2, "%s %s: expected a number in [%g, %g]", opt, s, lo, hi);
    return v;
}

/* The states of LOG on CHANNEL, each once (lockstep republishes a state while it waits), with
 * no gap: the re-simulation needs every tick's input. */
std::vector<msg_state_t> read_states(const char *path, const char *channel)
{
    char err[512];
    lcm_eventlog_t *log = bus_open_log(path, err, sizeof err);
    if (!log) fail(1, "%s", err);
    std::vector<msg_state_t> states;
    lcm_eventlog_event_t *ev;
    while ((ev = lcm_eventlog_read_next_event(log))) {
        msg_state_t s;
        if (strcmp(ev->channel, channel) == 0) {
            if (msg_state_decode(&s, ev->data, ev->datalen))
                fail(1, "%s: event %lld on %s does not decode as rig_state_t", path, (long long)ev->eventnum,
                     channel);
            if (states.empty() || s.seq == states.back().seq + 1) states.push_back(s);
            else if (s.seq > states.back().seq + 1)
                fail(1, "%s: states %lld..%lld are missing (a logger drop? the plant's own states.lcm has "
                     "every state)", path, (long long)states.back().seq + 1, (long long)s.seq - 1);
        }
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    if (states.size() < 2) fail(1, "%s: %zu states on %s: nothing to render", path, states.size(), channel);
    return states;
}

/* The plant's integration replayed: sample k is the true state at state k. */
std::vector<Sample> resimulate(const char *path, const std::vector<msg_state_t> &states, rig_config_t *cfg,
                               double *max_theta_err, double *max_tip_err)
{
    model_t *m = &cfg->model.model;
    char err[512];
    sim_t *sim = sim_create(m, m->x0, cfg->plant.rtol, cfg->plant.atol, err, sizeof err);
    if (!sim) fail(1, "%s", err);
    const flexarm_params_t *p = &cfg->model.p.flexarm;
    std::vector<Sample> out(states.size());
    int64_t t0 = states[0].utime;
    *max_theta_err = *max_tip_err = 0;
    for (size_t k = 0; k < states.size(); k++) {
        const msg_state_t &s = states[k];
        if (k > 0) {
            double u[MODEL_MAX_U] = {0}, f[MODEL_MAX_F] = {0};
            for (int j = 0; j < m->nu; j++) u[j] = s.applied[j];
            for (int j = 0; j < m->nf && j < states[k - 1].num_force; j++) f[j] = states[k - 1].force[j];
            double t_end = (double)((s.seq - states[0].seq) * cfg->period_us) * 1e-6;
            if (sim_advance(sim, t_end, u, f, err, sizeof err)) fail(1, "%s: re-simulating state %lld: %s", path,
                                                                     (long long)s.seq, err);
        }
        const double *x = sim_state(sim);
        out[k].t = (double)(s.utime - t0) * 1e-6;
        memcpy(out[k].x, x, sizeof(double) * (size_t)m->nx);
        double v_l = 0;
        flexarm_deflection(p, x + 1, p->beam_length, &v_l, NULL, NULL);
        double e_theta = std::fabs(x[0] - s.position[0]);
        double e_tip = s.num_aux > FLEXARM_AUX_TIP_DEFLECTION ? std::fabs(v_l - s.aux[FLEXARM_AUX_TIP_DEFLECTION])
                                                              : INFINITY;
        *max_theta_err = std::max(*max_theta_err, e_theta);
        *max_tip_err = std::max(*max_tip_err, e_tip);
        if (!(e_theta <= RESIM_TOLERANCE && e_tip <= RESIM_TOLERANCE))
            fail(1, "%s: state %lld: the model replayed with the logged torques gives hub angle %.9g rad, tip "
                 "deflection %.9g m; the log has %.9g rad, %.9g m (a real-time log, or another configuration "
                 "than --config/--set?)", path, (long long)s.seq, x[0], v_l, s.position[0],
                 s.num_aux > 0 ? s.aux[FLEXARM_AUX_TIP_DEFLECTION] : NAN);
    }
    sim_destroy(sim);
    return out;
}

/* The true state at log time T, linear between the states around it. */
void state_at(const std::vector<Sample> &samples, int nx, double t, double *x)
{
    size_t hi = std::lower_bound(samples.begin(), samples.end(), t,
                                 [](const Sample &s, double v) { return s.t < v; }) - samples.begin();
    if (hi == 0 || hi == samples.size()) {
        memcpy(x, samples[hi == 0 ? 0 : samples.size() - 1].x, sizeof(double) * (size_t)nx);
        return;
    }
    const Sample &a = samples[hi - 1], &b = samples[hi];
    double w = (t - a.t) / (b.t - a.t);
    for (int i = 0; i < nx; i++) x[i] = a.x[i] + w * (b.x[i] - a.x[i]);
}

/* Beam points (world, m) for state X: hub frame (x - 1/2 int v'^2, v) rotated by theta. */
std::vector<cv::Point2d> beam_world(const flexarm_params_t *p, const double *x)
{
    std::vector<cv::Point2d> pts(BEAM_POINTS + 1);
    double c = std::cos(x[0]), s = std::sin(x[0]), shortening = 0, prev_slope2 = 0, L = p->beam_length;
    for (int j = 0; j <= BEAM_POINTS; j++) {
        double xj = L * j / BEAM_POINTS, v, dv;
        flexarm_deflection(p, x + 1, xj, &v, &dv, NULL);
        if (j > 0) shortening += 0.25 * (prev_slope2 + dv * dv) * (L / BEAM_POINTS);   /* 1/2 trapezoid */
        prev_slope2 = dv * dv;
        double a = xj - shortening;
        pts[j] = { a * c - v * s, a * s + v * c };
    }
    return pts;
}

/* The table: a mottled wood-like surface with a 10 cm grid (in world units, through MAP) and a
 * fine grain, the same for every frame. */
cv::Mat background(cv::Size size, const Mapping &map)
{
    cv::RNG rng(20031201);
    cv::Mat coarse(std::max(2, size.height / 24), std::max(2, size.width / 24), CV_32FC1);
    rng.fill(coarse, cv::RNG::NORMAL, 0, 1);
    cv::Mat mottle, grain(size, CV_32FC1);
    cv::resize(coarse, mottle, size, 0, 0, cv::INTER_CUBIC);
    rng.fill(grain, cv::RNG::NORMAL, 0, 1);
    cv::Mat img(size, CV_8UC3);
    for (int y = 0; y < size.height; y++)
        for (int x = 0; x < size.width; x++) {
            double k = 12 * mottle.at<float>(y, x) + 5 * grain.at<float>(y, x);
            img.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(120 + k), cv::saturate_cast<uchar>(160 + k),
                                                cv::saturate_cast<uchar>(190 + k));
        }
    /* grid lines every 0.1 m over what the frame shows */
    double reach = (size.width + size.height) / map.scale + 1;
    for (int i = -(int)(reach * 10); i <= (int)(reach * 10); i++) {
        double g = i * 0.1;
        cv::line(img, map.pixel(g, -reach) * 16, map.pixel(g, reach) * 16, cv::Scalar(95, 130, 155), 1, cv::LINE_AA, 4);
        cv::line(img, map.pixel(-reach, g) * 16, map.pixel(reach, g) * 16, cv::Scalar(95, 130, 155), 1, cv::LINE_AA, 4);
    }
    return img;
}

cv::Point fixed(cv::Point2d p) { return { (int)std::lround(p.x * 16), (int)std::lround(p.y * 16) }; }

}  // namespace

int main(int argc, char **argv)
{
    static const char *const extra[] = { "--log=FILE", "--out=FILE", "--fps=N", "--size=WxH", "--start-ms=MS",
                                         "--duration=S", "--scale=PX_PER_M", "--hub=U,V", "--direction=DEG", NULL };
    static const cli_spec_t spec = {
        PROGRAM, "Renders a synthetic top view of a flexarm run from its log (the true beam shape, replayed).",
        extra,
        "  --log FILE        the run's states: the plant's states.lcm (lockstep), or log.lcm\n"
        "  --out FILE        video to write: .avi (MJPG) or .mp4 (mp4v); also FILE.csv (true tip\n"
        "                    pixel per frame) and FILE.mapping.yaml (the image mapping)\n"
        "  --fps N           frame rate (default 30)\n"
        "  --size WxH        frame size in pixels (default 640x480)\n"
        "  --start-ms MS     log time shown by the first frame (default 0; > 0: the video starts late)\n"
        "  --duration S      video length (default: to the log's last state)\n"
        "  --scale PX_PER_M  pixels per metre (default: fit the run in the frame)\n"
        "  --hub U,V         hub pixel (default: centre the run in the frame)\n"
        "  --direction DEG   image direction of theta = 0, counter-clockwise from +u (default 0)\n",
    };
    static rig_config_t cfg;
    cli_t cli;
    cli_parse(&cli, &spec, argc, argv, &cfg);
    if (strcmp(cfg.model.model.kind, "flexarm"))
        fail(2, "%s: rig.model = %s: rig-render draws the flexarm only", cli.config_path, cfg.model.model.kind);
    const char *log_path = cli_extra(&cli, "--log"), *out_path = cli_extra(&cli, "--out");
    if (!log_path || !out_path) fail(2, "--log FILE and --out FILE are required (see --help)");
    double fps = cli_extra(&cli, "--fps") ? number("--fps", cli_extra(&cli, "--fps"), 1, 1000) : 30;
    int width = 640, height = 480;
    if (const char *s = cli_extra(&cli, "--size")) {
        char tail;
        if (sscanf(s, "%dx%d%c", &width, &height, &tail) != 2 || width < 64 || height < 64 || width > 8192 ||
            height > 8192)
            fail(2, "--size %s: expected WxH, 64..8192 each", s);
    }
    double start = cli_extra(&cli, "--start-ms") ? number("--start-ms", cli_extra(&cli, "--start-ms"), -1e9, 1e9) / 1e3 : 0;
    std::string out = out_path, ext = out.substr(out.find_last_of('.') == std::string::npos ? out.size()
                                                                                             : out.find_last_of('.'));
    int fourcc;
    if (ext == ".avi") fourcc = cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
    else if (ext == ".mp4") fourcc = cv::VideoWriter::fourcc('m', 'p', '4', 'v');
    else fail(2, "--out %s: the name must end in .avi (MJPG) or .mp4", out_path);

    char channel[BUS_CHANNEL_LEN];
    bus_channel(channel, cfg.channel_prefix, "RIG_STATE");
    std::vector<msg_state_t> states = read_states(log_path, channel);
    const flexarm_params_t *p = &cfg.model.p.flexarm;
    if (states[0].num_strain != p->gauges || states[0].num_aux < FLEXARM_NAUX)
        fail(1, "%s: the states have %d strains and %d aux values; %s's flexarm has %d gauges and %d aux outputs",
             log_path, (int)states[0].num_strain, (int)states[0].num_aux, cli.config_path, (int)p->gauges, FLEXARM_NAUX);
    double e_theta, e_tip;
    std::vector<Sample> samples = resimulate(log_path, states, &cfg, &e_theta, &e_tip);
    int nx = cfg.model.model.nx;
    double t_end = samples.back().t;
    long frames = cli_extra(&cli, "--duration")
                      ? std::lround(number("--duration", cli_extra(&cli, "--duration"), 0, 1e6) * fps)
                      : (long)std::floor((t_end - start) * fps + 1e-9) + 1;
    if (frames < 1) fail(1, "--start-ms %g: after the log's last state (%.3f s): no frame to render", start * 1e3, t_end);

    /* The mapping: fit the beam's whole sweep (frames shown) unless given. */
    Mapping map = { 0, 0, 0, 0 };
    if (const char *s = cli_extra(&cli, "--direction")) map.direction_deg = number("--direction", s, -360, 360);
    double payload_r = 0.035, hub_r = 0.05;   /* m: the drawn markers */
    std::vector<double> x(nx);
    cv::Point2d lo(-hub_r, -hub_r), hi(hub_r, hub_r);
    for (long i = 0; i < frames; i++) {
        state_at(samples, nx, start + i / fps, x.data());
        for (const cv::Point2d &w : beam_world(p, x.data())) {
            Mapping unit = { 0, 0, map.direction_deg, 1 };
            cv::Point2d q = unit.pixel(w.x, w.y);   /* rotated, metres, image axes */
            lo = { std::min(lo.x, q.x - payload_r), std::min(lo.y, q.y - payload_r) };
            hi = { std::max(hi.x, q.x + payload_r), std::max(hi.y, q.y + payload_r) };
        }
    }
    map.scale = cli_extra(&cli, "--scale") ? number("--scale", cli_extra(&cli, "--scale"), 1e-3, 1e6)
                                           : 0.9 * std::min(width / (hi.x - lo.x), height / (hi.y - lo.y));
    if (const char *s = cli_extra(&cli, "--hub")) {
        char tail;
        if (sscanf(s, "%lf,%lf%c", &map.hub_u, &map.hub_v, &tail) != 2) fail(2, "--hub %s: expected U,V", s);
    } else {   /* centre the sweep; the hub on the pixel grid keeps the numbers readable */
        map.hub_u = std::round(width / 2.0 - map.scale * (lo.x + hi.x) / 2);
        map.hub_v = std::round(height / 2.0 - map.scale * (lo.y + hi.y) / 2);
    }

    std::string tmp = out.substr(0, out.size() - ext.size()) + ".tmp" + ext;
    partial = tmp;
    cv::VideoWriter writer(tmp, cv::CAP_ANY, fourcc, fps, cv::Size(width, height));
    if (!writer.isOpened()) fail(1, "%s: OpenCV cannot write this video (no %s encoder?)", out_path, ext.c_str());
    writer.set(cv::VIDEOWRITER_PROP_QUALITY, 95);
    std::string csv_path = out + ".csv", map_path = out + ".mapping.yaml";
    FILE *csv = fopen(csv_path.c_str(), "w");
    if (!csv) fail(1, "%s: cannot create: %s", csv_path.c_str(), strerror(errno));
    fprintf(csv, "frame,t_video,t_log,theta,tip_deflection,tip_u,tip_v\n");

    cv::Mat table = background(cv::Size(width, height), map), frame;
    const double L = p->beam_length;
    int beam_px = std::max(3, (int)std::lround(0.02 * map.scale));
    for (long i = 0; i < frames; i++) {
        double tv = i / fps, tl = start + tv;
        state_at(samples, nx, tl, x.data());
        table.copyTo(frame);
        std::vector<cv::Point2d> world = beam_world(p, x.data());
        std::vector<cv::Point> beam;
        for (const cv::Point2d &w : world) beam.push_back(fixed(map.pixel(w.x, w.y)));
        cv::Point2d hub = map.pixel(0, 0), tip = map.pixel(world.back().x, world.back().y);
        cv::circle(frame, fixed(hub), (int)std::lround(hub_r * map.scale * 16), cv::Scalar(60, 60, 60), cv::FILLED, cv::LINE_AA, 4);
        cv::polylines(frame, beam, false, cv::Scalar(225, 225, 215), beam_px, cv::LINE_AA, 4);
        cv::circle(frame, fixed(hub), (int)std::lround(0.3 * hub_r * map.scale * 16), cv::Scalar(200, 200, 200), cv::FILLED, cv::LINE_AA, 4);
        for (int g = 0; g < p->gauges; g++) {   /* the gauges: small orange patches on the beam */
            size_t j = (size_t)std::lround(p->gauge_position[g] / L * BEAM_POINTS);
            cv::circle(frame, beam[j], std::max(1, beam_px / 2) * 16, cv::Scalar(0, 140, 255), cv::FILLED, cv::LINE_AA, 4);
        }
        cv::circle(frame, fixed(tip), (int)std::lround(payload_r * map.scale * 16), cv::Scalar(40, 40, 220), cv::FILLED, cv::LINE_AA, 4);
        writer.write(frame);
        double v_l;
        flexarm_deflection(p, x.data() + 1, L, &v_l, NULL, NULL);
        fprintf(csv, "%ld,%.6f,%.6f,%.9g,%.9g,%.4f,%.4f\n", i, tv, tl, x[0], v_l, tip.x, tip.y);
    }
    writer.release();
    if (fclose(csv)) fail(1, "%s: write failed", csv_path.c_str());
    FILE *mf = fopen(map_path.c_str(), "w");
    if (!mf) fail(1, "%s: cannot create: %s", map_path.c_str(), strerror(errno));
    fprintf(mf,
            "# rig-render: the image mapping of %s (rig-overlay --mapping reads the mapping: section).\n"
            "# World: X along the beam at theta = 0, Y 90 deg counter-clockwise seen from above, metres;\n"
            "#   u = hub_u + s (X cos d - Y sin d),  v = hub_v - s (X sin d + Y cos d)\n"
            "mapping:\n  hub_u: %.6f\n  hub_v: %.6f\n  direction_deg: %.6f\n  pixels_per_metre: %.6f\n"
            "video:\n  width: %d\n  height: %d\n  fps: %g\n  frames: %ld\n  start_ms: %.3f   # log time of frame 0\n"
            "replay:   # the model replayed with the logged torques vs the log, largest difference\n"
            "  hub_angle_rad: %.3g\n  tip_deflection_m: %.3g\n",
            out_path, map.hub_u, map.hub_v, map.direction_deg, map.scale, width, height, fps, frames, start * 1e3,
            e_theta, e_tip);
    if (fclose(mf)) fail(1, "%s: write failed", map_path.c_str());
    if (rename(tmp.c_str(), out_path)) fail(1, "%s: cannot rename from %s: %s", out_path, tmp.c_str(), strerror(errno));
    fprintf(stderr, "%s: %s: %ld frames %dx%d at %g fps from log time %.3f s; %.1f px/m; replay matches the log "
            "to %.1e rad, %.1e m\n", PROGRAM, out_path, frames, width, height, fps, start, map.scale, e_theta, e_tip);
    return 0;
}
