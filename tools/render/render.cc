/* render.cc - rig-render: a synthetic top view of a flexarm run, drawn from the simulator's true
 * state, so the strain-gauge overlay (rig-overlay) can be shown and tested without a camera.
 *
 *   rig-render --config config/flexarm.yaml [--set K=V]... --log RUN/states.lcm --out arm.avi
 *              [--fps 30] [--size 640x480] [--start-ms 0] [--duration S]
 *              [--scale PX_PER_M] [--hub U,V] [--direction DEG]
 *
 * The true beam shape. The flexarm model publishes its flexible coordinates in RIG_STATE.aux
 * (tip_deflection, tip_velocity, q_f1 .. q_fnu), so the beam is drawn from the simulator's own state,
 * lockstep or real time: v(x) = phi(x)^T q_f with the shapes of the rig file's model (with the run's
 * --set), foreshortened as the model's second-order kinematics say: the point x of the beam sits at
 * (x - 1/2 int_0^x v'^2, v(x)) in the hub frame (flexarm.md §2.1). That the shapes are the run's is
 * checked on every state: through them the logged q_f must give the logged tip deflection and gauge
 * strains (to 1e-9 m and 1e-6 microstrain: the plant computed them from the same q_f); otherwise, or
 * with another number of modes, or a log from before q_f was published, the render stops with the
 * reason.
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
 * Every output (video, CSV, mapping) is written under a temporary name (NAME.tmp.EXT) and renamed
 * when the whole render succeeded: MJPG in AVI for .avi (OpenCV's own writer, always there), mp4v
 * in MP4 for .mp4 (FFmpeg). Exit 0 ok, 1 runtime failure, 2 usage. */
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "video_common.hh"

extern "C" {
#include "rig/cli.h"
}

#define PROGRAM "rig-render"
#define TIP_TOLERANCE 1e-9     /* m: the logged tip deflection vs the one from the logged q_f */
#define STRAIN_TOLERANCE 1e-12 /* strain (1e-6 microstrain): likewise for the gauges */

using video::fail;
using video::fixed;
using video::number;

namespace
{

struct Sample { /* the true state at one state of the log */
    double t;   /* s since the first state */
    double theta;
    double qf[FLEXARM_MAX_MODES];
};

/* The true states of LOG: hub angle and the published q_f, each checked against the shapes of
 * P (the logged tip deflection and strains again from q_f); *TIP_ERR, *STRAIN_ERR: the largest
 * differences. */
std::vector<Sample> read_true_states(const char *path, const char *channel, const char *config_path,
                                     const flexarm_params_t *p, double *tip_err, double *strain_err)
{
    std::vector<Sample> out;
    int64_t t0 = 0;
    const int nu = p->d.nu;
    *tip_err = *strain_err = 0;
    long events = video::read_states(path, channel, [&](const msg_state_t &s) {
        if (s.num_strain != p->gauges)
            fail(1, "%s: state %lld has %d strains; %s's flexarm has %d gauges", path, (long long)s.seq,
                 (int)s.num_strain, config_path, (int)p->gauges);
        if (s.num_aux == FLEXARM_AUX_QF)
            fail(1,
                 "%s: the states carry no modal coordinates (aux is tip_deflection, tip_velocity only: a log "
                 "from before the flexarm published q_f1..); record the run again to render it",
                 path);
        if (s.num_aux != FLEXARM_AUX_QF + nu)
            fail(1,
                 "%s: state %lld has %d aux values, %d modal coordinates after tip_deflection, tip_velocity; "
                 "%s's flexarm has model.modes = %d (the run's --set?)",
                 path, (long long)s.seq, (int)s.num_aux, (int)s.num_aux - FLEXARM_AUX_QF, config_path, nu);
        Sample x;
        if (out.empty()) t0 = s.utime;
        x.t = (double)(s.utime - t0) * 1e-6;
        x.theta = s.position[0];
        memcpy(x.qf, s.aux + FLEXARM_AUX_QF, sizeof(double) * (size_t)nu);
        double v_l, e_strain = 0;
        flexarm_deflection(p, x.qf, p->beam_length, &v_l, NULL, NULL);
        double e_tip = std::fabs(v_l - s.aux[FLEXARM_AUX_TIP_DEFLECTION]);
        for (int g = 0; g < p->gauges; g++) {
            double ddv;
            flexarm_deflection(p, x.qf, p->gauge_position[g], NULL, NULL, &ddv);
            e_strain = std::max(e_strain, std::fabs(0.5 * p->beam_thickness * ddv - s.strain[g]));
        }
        if (!(e_tip <= TIP_TOLERANCE && e_strain <= STRAIN_TOLERANCE))
            fail(1,
                 "%s: state %lld: the logged q_f through %s's mode shapes give tip deflection %.9g m (the log "
                 "has %.9g m) and gauge strains off by up to %.3g microstrain: the run had another beam (shapes, "
                 "length, payload, thickness, gauges; its --set?)",
                 path, (long long)s.seq, config_path, v_l, s.aux[FLEXARM_AUX_TIP_DEFLECTION], e_strain * 1e6);
        *tip_err = std::max(*tip_err, e_tip);
        *strain_err = std::max(*strain_err, e_strain);
        if (!out.empty() && !(x.t > out.back().t))
            fail(1, "%s: state %lld: its time does not follow the state before it", path, (long long)s.seq);
        out.push_back(x);
    });
    if (out.size() < 2)
        fail(1, "%s: %zu states on %s in its %ld events: nothing to render", path, out.size(), channel, events);
    return out;
}

/* The true state at log time T, linear between the states around it; before the first state or
 * after the last, that state. */
Sample state_at(const std::vector<Sample> &samples, int nu, double t)
{
    video::Between at;
    video::between(samples, std::min(std::max(t, samples.front().t), samples.back().t), &at);
    const Sample &a = samples[at.a], &b = samples[at.b];
    Sample x;
    x.t = t;
    x.theta = a.theta + at.w * (b.theta - a.theta);
    for (int i = 0; i < nu; i++) x.qf[i] = a.qf[i] + at.w * (b.qf[i] - a.qf[i]);
    return x;
}

/* The table: a mottled wood-like surface with a 10 cm grid (in world units, through MAP) and a
 * fine grain, the same for every frame. */
cv::Mat background(cv::Size size, const video::Mapping &map)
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
    double reach = (size.width + size.height) / map.scale() + 1;
    for (int i = -(int)(reach * 10); i <= (int)(reach * 10); i++) {
        double g = i * 0.1;
        cv::line(img, fixed(map.pixel({ g, -reach })), fixed(map.pixel({ g, reach })), cv::Scalar(95, 130, 155), 1,
                 cv::LINE_AA, 4);
        cv::line(img, fixed(map.pixel({ -reach, g })), fixed(map.pixel({ reach, g })), cv::Scalar(95, 130, 155), 1,
                 cv::LINE_AA, 4);
    }
    return img;
}

/* ---- the command line ------------------------------------------------------------------------ */

struct Options {
    const char *log_path, *out_path;
    double fps;
    int width, height;
    double start; /* s: log time of frame 0 */
};

void parse_command_line(int argc, char **argv, cli_t *cli, rig_config_t *cfg)
{
    static const char *const extra[] = {
        "--log=FILE",   "--out=FILE",       "--fps=N",   "--size=WxH",      "--start-ms=MS",
        "--duration=S", "--scale=PX_PER_M", "--hub=U,V", "--direction=DEG", NULL
    };
    static const cli_spec_t spec = {
        PROGRAM,
        "Renders a synthetic top view of a flexarm run from its log (the true beam shape, logged).",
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
    cli_parse(cli, &spec, argc, argv, cfg);
    if (strcmp(cfg->model.model.kind, "flexarm"))
        fail(2, "%s: rig.model = %s: rig-render draws the flexarm only", cli->config_path, cfg->model.model.kind);
}

/* The options read before the log (--duration and the mapping's wait for its states). */
Options options_from(const cli_t *cli)
{
    Options o;
    o.log_path = cli_extra(cli, "--log");
    o.out_path = cli_extra(cli, "--out");
    if (!o.log_path || !o.out_path) fail(2, "--log FILE and --out FILE are required (see --help)");
    o.fps = cli_extra(cli, "--fps") ? number("--fps", cli_extra(cli, "--fps"), 1, 1000) : 30;
    o.width = 640;
    o.height = 480;
    if (const char *s = cli_extra(cli, "--size")) {
        char tail;
        if (sscanf(s, "%dx%d%c", &o.width, &o.height, &tail) != 2 || o.width < 64 || o.height < 64 || o.width > 8192 ||
            o.height > 8192)
            fail(2, "--size %s: expected WxH, 64..8192 each", s);
    }
    o.start = cli_extra(cli, "--start-ms") ? number("--start-ms", cli_extra(cli, "--start-ms"), -1e9, 1e9) / 1e3 : 0;
    video::video_fourcc(o.out_path); /* a name of no known video is a usage error before any work */
    return o;
}

/* The number of frames: --duration, or to the log's last state. */
long frame_count(const cli_t *cli, const Options &o, const std::vector<Sample> &samples)
{
    double t_end = samples.back().t;
    long frames = cli_extra(cli, "--duration")
                      ? std::lround(number("--duration", cli_extra(cli, "--duration"), 0, 1e6) * o.fps)
                      : (long)std::floor((t_end - o.start) * o.fps + 1e-9) + 1;
    if (frames < 1)
        fail(1, "--start-ms %g: after the log's last state (%.3f s): no frame to render", o.start * 1e3, t_end);
    return frames;
}

/* ---- the image mapping ------------------------------------------------------------------------ */

const double PAYLOAD_R = 0.035, HUB_R = 0.05; /* m: the drawn markers */

struct Placement { /* what OUT.mapping.yaml says */
    double hub_u, hub_v, direction, scale;
};

/* The mapping from the options, the rest fitted to the beam's whole sweep over the frames shown:
 * the scale to fit it with a margin, the hub to centre it. */
Placement fit_mapping(const cli_t *cli, const Options &o, const flexarm_params_t *p, const std::vector<Sample> &samples,
                      long frames)
{
    Placement m = { 0, 0, 0, 0 };
    if (const char *s = cli_extra(cli, "--direction")) m.direction = number("--direction", s, -360, 360);
    const video::Mapping turn = video::Mapping::simple(0, 0, m.direction, 1); /* metres, image axes */
    cv::Point2d lo(-HUB_R, -HUB_R), hi(HUB_R, HUB_R);
    for (long i = 0; i < frames; i++) {
        Sample x = state_at(samples, p->d.nu, o.start + i / o.fps);
        for (const cv::Point2d &w : video::beam_world(p, x.theta, x.qf)) {
            cv::Point2d q = turn.pixel(w);
            lo = { std::min(lo.x, q.x - PAYLOAD_R), std::min(lo.y, q.y - PAYLOAD_R) };
            hi = { std::max(hi.x, q.x + PAYLOAD_R), std::max(hi.y, q.y + PAYLOAD_R) };
        }
    }
    m.scale = cli_extra(cli, "--scale") ? number("--scale", cli_extra(cli, "--scale"), 1e-3, 1e6)
                                        : 0.9 * std::min(o.width / (hi.x - lo.x), o.height / (hi.y - lo.y));
    if (const char *s = cli_extra(cli, "--hub")) {
        cv::Point2d hub = video::pixel_option("--hub", s);
        m.hub_u = hub.x;
        m.hub_v = hub.y;
    } else { /* centre the sweep; the hub on the pixel grid keeps the numbers readable */
        m.hub_u = std::round(o.width / 2.0 - m.scale * (lo.x + hi.x) / 2);
        m.hub_v = std::round(o.height / 2.0 - m.scale * (lo.y + hi.y) / 2);
    }
    return m;
}

/* ---- the frames --------------------------------------------------------------------------------- */

/* The arm in state X over FRAME (the table already there): hub, beam, gauges, payload. Returns
 * the tip pixel. */
cv::Point2d draw_arm(cv::Mat &frame, const flexarm_params_t *p, const video::Mapping &map, double scale,
                     const Sample &x)
{
    const double L = p->beam_length;
    int beam_px = std::max(3, (int)std::lround(0.02 * scale));
    std::vector<cv::Point2d> world = video::beam_world(p, x.theta, x.qf);
    std::vector<cv::Point> beam;
    for (const cv::Point2d &w : world) beam.push_back(fixed(map.pixel(w)));
    cv::Point2d hub = map.pixel({ 0, 0 }), tip = map.pixel(world.back());
    cv::circle(frame, fixed(hub), (int)std::lround(HUB_R * scale * 16), cv::Scalar(60, 60, 60), cv::FILLED, cv::LINE_AA,
               4);
    cv::polylines(frame, beam, false, cv::Scalar(225, 225, 215), beam_px, cv::LINE_AA, 4);
    cv::circle(frame, fixed(hub), (int)std::lround(0.3 * HUB_R * scale * 16), cv::Scalar(200, 200, 200), cv::FILLED,
               cv::LINE_AA, 4);
    for (int g = 0; g < p->gauges; g++) { /* the gauges: small orange patches on the beam */
        size_t j = (size_t)std::lround(p->gauge_position[g] / L * VIDEO_BEAM_POINTS);
        cv::circle(frame, beam[j], std::max(1, beam_px / 2) * 16, cv::Scalar(0, 140, 255), cv::FILLED, cv::LINE_AA, 4);
    }
    cv::circle(frame, fixed(tip), (int)std::lround(PAYLOAD_R * scale * 16), cv::Scalar(40, 40, 220), cv::FILLED,
               cv::LINE_AA, 4);
    return tip;
}

/* The video OUT and its CSV of true tips, frame by frame. */
void render_frames(const Options &o, const flexarm_params_t *p, const Placement &m, const std::vector<Sample> &samples,
                   long frames, const std::string &csv_path)
{
    const video::Mapping map = video::Mapping::simple(m.hub_u, m.hub_v, m.direction, m.scale);
    cv::VideoWriter writer;
    video::open_video_writer(writer, o.out_path, o.fps, cv::Size(o.width, o.height));
    FILE *csv = video::create_text(csv_path);
    fputs(video::TIPS_CSV_HEADER, csv);

    cv::Mat table = background(cv::Size(o.width, o.height), map), frame;
    for (long i = 0; i < frames; i++) {
        double tv = i / o.fps, tl = o.start + tv;
        Sample x = state_at(samples, p->d.nu, tl);
        table.copyTo(frame);
        cv::Point2d tip = draw_arm(frame, p, map, m.scale, x);
        writer.write(frame);
        double v_l;
        flexarm_deflection(p, x.qf, p->beam_length, &v_l, NULL, NULL);
        fprintf(csv, "%ld,%.6f,%.6f,%.12g,%.12g,%.4f,%.4f\n", i, tv, tl, x.theta, v_l, tip.x, tip.y);
    }
    writer.release();
    video::close_text(csv, csv_path);
}

/* OUT.mapping.yaml: the mapping (rig-overlay --mapping reads it), the video, and how well the
 * logged q_f gave the logged outputs. */
void write_mapping(const std::string &map_path, const Options &o, const Placement &m, long frames, size_t states,
                   double e_tip, double e_strain)
{
    FILE *mf = video::create_text(map_path);
    fprintf(mf,
            "# rig-render: the image mapping of %s (rig-overlay --mapping reads the mapping: section).\n"
            "# World: X along the beam at theta = 0, Y 90 deg counter-clockwise seen from above, metres;\n"
            "#   u = hub_u + s (X cos d - Y sin d),  v = hub_v - s (X sin d + Y cos d)\n"
            "mapping:\n  hub_u: %.6f\n  hub_v: %.6f\n  direction_deg: %.6f\n  pixels_per_metre: %.6f\n"
            "video:\n  width: %d\n  height: %d\n  fps: %g\n  frames: %ld\n  start_ms: %.3f   # log time of frame 0\n"
            "states:   # the logged q_f through the model's shapes vs the logged outputs, largest difference\n"
            "  count: %zu\n  tip_deflection_m: %.3g\n  strain: %.3g\n",
            o.out_path, m.hub_u, m.hub_v, m.direction, m.scale, o.width, o.height, o.fps, frames, o.start * 1e3, states,
            e_tip, e_strain);
    video::close_text(mf, map_path);
}

}   // namespace

int main(int argc, char **argv)
{
    video::program = PROGRAM;
    static rig_config_t cfg;
    cli_t cli;
    parse_command_line(argc, argv, &cli, &cfg);
    const Options o = options_from(&cli);
    const std::string out = o.out_path, csv_path = out + ".csv", map_path = out + ".mapping.yaml";

    char channel[BUS_CHANNEL_LEN];
    bus_channel(channel, cfg.channel_prefix, "RIG_STATE");
    const flexarm_params_t *p = &cfg.model.p.flexarm;
    double e_tip, e_strain;
    std::vector<Sample> samples = read_true_states(o.log_path, channel, cli.config_path, p, &e_tip, &e_strain);
    long frames = frame_count(&cli, o, samples);
    Placement m = fit_mapping(&cli, o, p, samples, frames);

    render_frames(o, p, m, samples, frames, csv_path);
    write_mapping(map_path, o, m, frames, samples.size(), e_tip, e_strain);
    for (const std::string &f : { out, csv_path, map_path }) video::commit_output(f);
    fprintf(stderr,
            "%s: %s: %ld frames %dx%d at %g fps from log time %.3f s; %.1f px/m; %zu states, whose q_f give "
            "the logged tip deflection to %.1e m and strains to %.1e\n",
            PROGRAM, o.out_path, frames, o.width, o.height, o.fps, o.start, m.scale, samples.size(), e_tip, e_strain);
    return 0;
}
