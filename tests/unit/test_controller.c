/* rig-controller's core (controller/controller.h) driven directly: states, targets and operator
 * inputs as bytes with injected times, the commands read from the struct (no bus) or received
 * on memq:// (LCM's in-process provider). Expectations are computed here from the rig file's
 * numbers (probe-r1: one DC axis, the cascade), not through the law's code. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <lcm/lcm.h>
#include "testing.h"
#include "controller/controller.h"
#include "rig_operator_t.h"
#include "rig_probe_target_t.h"
#include "rig_status_t.h"

#define R1 "config/probe-r1.yaml"
#define T0 1000000000 /* monotonic clock of the tests, us (0 means "not waiting" to the core) */
#define PERIOD 1000

static rig_config_t cfg;
static controller_t c;
static int64_t fake_now;
static int64_t fake_clock(void) { return fake_now; }

/* The core on RIG with --set SETS (NULL-terminated); lockstep as asked. */
static int start(const char *rig, bool lockstep, const char *const *sets, char err[ERR_LEN])
{
    size_t n = 0;
    while (sets && sets[n]) n++;
    if (rig_config_load(&cfg, rig, sets, n, err)) fail_msg("%s", err);
    const controller_options_t opt = { lockstep, false };
    int rc = controller_init(&c, &cfg, &opt, err);
    c.monotonic_us = fake_clock;
    return rc;
}

static void start_ok(const char *rig, bool lockstep, const char *const *sets)
{
    char err[ERR_LEN];
    if (start(rig, lockstep, sets, err)) fail_msg("%s", err);
}

/* State SEQ arriving at NOW (monotonic), which becomes the tests' clock. */
static void state_at(int64_t seq, double q, double qd, int32_t fault, int64_t now)
{
    msg_state_t s = {
        .utime = seq * PERIOD, .seq = seq, .num_joints = 1, .position = { q }, .velocity = { qd }, .fault = fault
    };
    uint8_t buf[MSG_MAX_BYTES];
    int n = msg_state_encode(&s, buf, sizeof buf);
    assert_true(n > 0);
    fake_now = now;
    controller_on_state(&c, buf, n, fake_now, s.utime + 50);
}

static void state(int64_t seq, double q, double qd, int32_t fault) { state_at(seq, q, qd, fault, T0 + seq * PERIOD); }

static void operate(int8_t action, const char *law)
{
    rig_operator_t op = { .utime = 0, .action = action, .law = (char *)(law ? law : "") };
    uint8_t buf[256];
    int n = rig_operator_t_encode(buf, 0, sizeof buf, &op);
    assert_true(n > 0);
    controller_on_operator(&c, buf, n);
}

static void target(int64_t utime, int64_t next_utime, double q)
{
    msg_joint_target_t t = { .utime = utime,
                             .next_utime = next_utime,
                             .num_joints = 1,
                             .position = { q },
                             .velocity = { NAN },
                             .acceleration = { NAN } };
    uint8_t buf[MSG_MAX_BYTES];
    int n = msg_joint_target_encode(&t, buf, sizeof buf);
    assert_true(n > 0);
    controller_on_target(&c, buf, n);
}

static void tick(void) { controller_tick(&c, fake_now); }

static rig_status_t last_status(void)
{
    rig_status_t s;
    assert_true(c.status_len > 0);
    assert_true(rig_status_t_decode(c.status_buf, 0, c.status_len, &s) > 0);
    return s;
}

/* The cascade's first tick after a bumpless enable, from probe-r1.yaml's gains: position P
 * (kp 55 1/s, limit 13 rad/s), speed PI on the motor shaft (kp 0.551, ki 4 per s, limit 24 V),
 * the joint-to-motor ratio -(D1/D0) r of its transmission. */
static double cascade_first_tick(double q_ref, double q, double qd)
{
    double ratio = -(0.013 / 0.042) * 0.0325732899;
    double w_ref = fmin(fmax(55.0 * (q_ref - q), -13), 13);
    double e = (w_ref - qd) / ratio;
    return fmin(fmax(0.551 * e + 4.0 * 1e-3 * e, -24), 24);
}

static void state_in_command_out(void **unused)
{
    start_ok(R1, false, NULL);
    assert_string_equal(c.law->name, "cascade");
    state(0, 0.2, 0, 0);
    tick();
    assert_int_equal(c.command.seq, 1); /* answered, disabled: zero */
    assert_int_equal(c.command.state_seq, 0);
    assert_int_equal(c.command.mode, RIG_COMMAND_T_MODE_DISABLED);
    assert_true(c.command.value[0] == 0);
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_ENABLED);
    state(1, 0.2001, 0.05, 0);
    tick();
    assert_int_equal(c.command.state_seq, 1);
    assert_int_equal(c.command.utime, 1 * PERIOD);
    assert_int_equal(c.command.mode, RIG_COMMAND_T_MODE_VOLTAGE);
    assert_close(c.command.value[0], cascade_first_tick(0.2, 0.2001, 0.05), 1e-12, 1e-9, "voltage");
    /* the bytes of the last command are the command */
    msg_command_t sent;
    assert_int_equal(msg_command_decode(&sent, c.buf, c.buf_len), 0);
    assert_true(sent.value[0] == c.command.value[0]);
    /* real time: lateness counted, wall utime + 50 us */
    assert_int_equal(c.lateness.count, 2);
    controller_close(&c);
}

static void lockstep_answers_the_states_seq(void **unused)
{
    start_ok(R1, true, (const char *const[]){ "controller.start_enabled=true", NULL });
    state(0, 0, 0, 0);
    tick();
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_ENABLED); /* start_enabled on the first state */
    uint8_t first[MSG_MAX_BYTES];
    int first_len = c.buf_len;
    memcpy(first, c.buf, (size_t)first_len);
    state(0, 0.5, 0, 0); /* a resend (same seq): the same bytes again, the law not stepped */
    tick();
    assert_int_equal(c.command.seq, 1);
    assert_int_equal(c.buf_len, first_len);
    assert_memory_equal(c.buf, first, (size_t)first_len);
    state(4, 0, 0, 0); /* states 1..3 lost */
    tick();
    assert_int_equal(c.command.state_seq, 4);
    assert_int_equal(c.missed_states, 3);
    assert_int_equal(c.lateness.count, 0); /* sim time: no lateness */
    /* a resend of state 0 overtaken by the network (it comes after 4 was answered): passed over,
     * no second command for it (a relay with jitter did this, issue 15) */
    state(0, 0, 0, 0);
    tick();
    assert_int_equal(c.command.seq, 2);
    assert_int_equal(c.command.state_seq, 4);
    assert_int_equal(c.late_states, 1);
    assert_int_equal(c.rejected_state, 1); /* the altered "resend" above, not this one */
    state(6, 0, 0, 0);                     /* waiting (not ticked), then 5 arrives late: 6 stays the one to answer */
    state(5, 0, 0, 0);
    tick();
    assert_int_equal(c.command.state_seq, 6);
    assert_int_equal(c.late_states, 2);
    controller_close(&c);
}

/* Lockstep: a state waits for the target the stream promised for its time; a stream that dies
 * is given up after controller.lockstep_wait_us and counted as a target that never came. */
static void ready_waits_for_promised_targets(void **unused)
{
    start_ok(R1, true,
             (const char *const[]){ "controller.start_enabled=true", "controller.lockstep_wait_us=5000", NULL });
    target(0, 2 * PERIOD, 0.1); /* the next one is due at 2 ms */
    state(0, 0, 0, 0);
    tick();
    state(1, 0, 0, 0);
    tick();
    assert_int_equal(c.command.state_seq, 1);
    state(2, 0, 0, 0);
    tick();
    assert_int_equal(c.command.seq, 2); /* state 2 waits */
    assert_int_equal(controller_wait_us(&c), CONTROLLER_LOCKSTEP_POLL_US);
    target(2 * PERIOD, 3 * PERIOD, 0.3);
    fake_now += 100;
    tick();
    assert_int_equal(c.command.seq, 3); /* answered once it came */
    assert_int_equal(c.command.state_seq, 2);
    assert_int_equal(controller_wait_us(&c), cfg.controller.status_period_us);
    state(3, 0, 0, 0); /* the stream dies */
    tick();
    assert_int_equal(c.command.seq, 3);
    fake_now += 4999;
    tick();
    assert_int_equal(c.command.seq, 3);
    fake_now += 1;
    tick();
    assert_int_equal(c.command.seq, 4);
    assert_int_equal(c.rejected_target, 1);
    controller_close(&c);
}

static void stale_state_faults(void **unused)
{
    start_ok(R1, false, NULL);
    state(0, 0, 0, 0);
    tick();
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
    int64_t seq = c.status_seq;
    fake_now += cfg.controller.state_timeout_us; /* exactly the timeout: not yet */
    controller_tick(&c, fake_now);
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_ENABLED);
    fake_now += 1;
    controller_tick(&c, fake_now);
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_FAULT);
    assert_true(c.modes.fault & RIG_STATUS_T_FAULT_STATE_STALE);
    assert_int_equal(c.status_seq, seq + 1); /* silent plant: still reported */
    rig_status_t s = last_status();
    assert_int_equal(s.mode, RIG_STATUS_T_MODE_FAULT);
    assert_string_equal(s.law, "cascade");
    rig_status_t_decode_cleanup(&s);
    controller_tick(&c, fake_now); /* something came (not a state): the next report a period on */
    assert_int_equal(c.status_seq, seq + 1);
    fake_now += cfg.controller.status_period_us;
    controller_tick(&c, fake_now);
    assert_int_equal(c.status_seq, seq + 2);
    state(1, 0, 0, 0); /* the plant is back: the fault stays latched */
    tick();
    assert_int_equal(c.command.mode, RIG_COMMAND_T_MODE_DISABLED);
    assert_true(c.command.value[0] == 0);
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL); /* refused until a reset */
    assert_int_equal(c.rejected_operator, 1);
    operate(RIG_OPERATOR_T_ACTION_RESET, NULL);
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_ENABLED);
    controller_close(&c);
}

/* Issue 12, D4: a plant that dies while a teleop streams. Targets keep coming, so no wait ends
 * empty; the controller still faults within the timeout and reports RIG_STATUS at its period
 * (20 ms) on the monotonic clock, saying FAULT and STATE_STALE, with the reason for stderr. */
static void silent_plant_reported_while_targets_stream(void **unused)
{
    start_ok(R1, false, NULL);
    state(0, 0, 0, 0);
    tick();
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
    int64_t seq = c.status_seq, dead = fake_now, period = cfg.controller.status_period_us;
    for (int i = 1; i <= 30; i++) { /* 300 ms of a 100 Hz stream, nothing else */
        fake_now = dead + i * 10000;
        target(fake_now, fake_now + 10000, 0.1);
        controller_tick(&c, fake_now);
        if (fake_now - dead <= cfg.controller.state_timeout_us)
            assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_ENABLED);
        else assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_FAULT);
    }
    assert_true(c.modes.fault & RIG_STATUS_T_FAULT_STATE_STALE);
    assert_string_equal(c.fault_why, "no state from the plant for 60 ms");
    /* from the fault at 60 ms on, one every period: 60, 80, ..., 300 ms */
    int64_t expected = (300000 - 60000) / period + 1;
    assert_int_equal(c.status_seq - seq, expected);
    rig_status_t s = last_status();
    assert_int_equal(s.mode, RIG_STATUS_T_MODE_FAULT);
    assert_true(s.fault & RIG_STATUS_T_FAULT_STATE_STALE);
    rig_status_t_decode_cleanup(&s);
    controller_close(&c);
}

/* Issue 12, W6: a controller frozen (SIGSTOP) wakes up with a state pending. A wake-up later than
 * its wait by more than the state timeout faults it before that state is answered (zero, not
 * what the loop would have said); at the timeout exactly it does not. Disabled, it stays so. */
static void frozen_controller_faults_on_waking(void **unused)
{
    start_ok(R1, false, NULL);
    state(0, 0, 0, 0);
    tick();
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
    /* the state that woke it arrived while it was frozen: it is fresh, we are not */
    state_at(1, 0, 0, 0, T0 + controller_wait_us(&c) + cfg.controller.state_timeout_us); /* late by the timeout */
    tick();
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_ENABLED);
    assert_int_equal(c.command.mode, RIG_COMMAND_T_MODE_VOLTAGE);
    state_at(2, 0.1, 0, 0, fake_now + controller_wait_us(&c) + 300000); /* 300 ms frozen */
    tick();
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_FAULT);
    assert_true(c.modes.fault & RIG_STATUS_T_FAULT_STATE_STALE);
    assert_int_equal(c.command.state_seq, 2);
    assert_int_equal(c.command.mode, RIG_COMMAND_T_MODE_DISABLED);
    assert_true(c.command.value[0] == 0);
    assert_string_equal(c.fault_why, "woke 300 ms later than its wait asked (frozen?)");
    operate(RIG_OPERATOR_T_ACTION_RESET, NULL);
    state_at(3, 0.1, 0, 0, fake_now + controller_wait_us(&c) + 300000); /* disabled: a late wake-up is harmless */
    tick();
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_DISABLED);
    controller_close(&c);
}

/* Issue 12, W6: the plant's FAULT_CONTROLLER_LOST faults an enabled controller when it begins; a
 * controller enabled while states sent before the plant saw the enable still carry it does not. */
static void plant_lost_controller_faults(void **unused)
{
    start_ok(R1, false, NULL);
    state(0, 0, 0, RIG_STATE_T_FAULT_CONTROLLER_LOST); /* a restarted controller: the plant latched */
    tick();
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
    state(1, 0, 0, RIG_STATE_T_FAULT_CONTROLLER_LOST | RIG_STATE_T_FAULT_COMMAND_STALE);
    tick();
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_ENABLED);
    state(2, 0, 0, 0); /* the plant saw the enable */
    tick();
    state(3, 0, 0, RIG_STATE_T_FAULT_CONTROLLER_LOST | RIG_STATE_T_FAULT_COMMAND_STALE);
    tick();
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_FAULT);
    assert_true(c.modes.fault & RIG_STATUS_T_FAULT_PLANT);
    assert_int_equal(c.command.mode, RIG_COMMAND_T_MODE_DISABLED);
    controller_close(&c);
}

static void operator_modes_and_plant_faults(void **unused)
{
    start_ok(R1, false, NULL);
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL); /* no state yet: refused */
    assert_int_equal(c.rejected_operator, 1);
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_DISABLED);
    state(0, 0, 0, 0);
    tick();
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
    operate(RIG_OPERATOR_T_ACTION_DISABLE, NULL);
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_DISABLED);
    operate(RIG_OPERATOR_T_ACTION_ESTOP, NULL);
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_ESTOP);
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
    assert_int_equal(c.rejected_operator, 2);
    operate(RIG_OPERATOR_T_ACTION_RESET, NULL);
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_DISABLED);
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
    /* the plant's e-stop: when it begins, not while states still carry it */
    state(1, 0, 0, RIG_STATE_T_FAULT_ESTOP);
    tick();
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_ESTOP);
    operate(RIG_OPERATOR_T_ACTION_RESET, NULL);
    state(2, 0, 0, RIG_STATE_T_FAULT_ESTOP);
    tick();
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_DISABLED);
    /* a drive fault while enabled faults the controller; a stale command does not */
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
    state(3, 0, 0, RIG_STATE_T_FAULT_COMMAND_STALE);
    tick();
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_ENABLED);
    state(4, 0, 0, RIG_STATE_T_FAULT_DRIVE);
    tick();
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_FAULT);
    assert_true(c.modes.fault & RIG_STATUS_T_FAULT_PLANT);
    assert_int_equal(c.command.mode, RIG_COMMAND_T_MODE_DISABLED);
    operate(99, NULL); /* an unknown action */
    assert_int_equal(c.rejected_operator, 3);
    controller_close(&c);
}

/* controller.laws: a switch only while disabled or at rest, never in FAULT, to a law the rig has. */
static void law_switch(void **unused)
{
    start_ok("config/exo2.yaml", false, (const char *const[]){ "controller.laws=cascade", NULL });
    assert_int_equal(c.num_laws, 2);
    assert_string_equal(c.law->name, "stiffness");
    assert_int_equal(c.law->num_values, 4);
    operate(RIG_OPERATOR_T_ACTION_SELECT_LAW, "cascade"); /* no state yet: disabled, allowed */
    assert_string_equal(c.law->name, "cascade");
    operate(RIG_OPERATOR_T_ACTION_SELECT_LAW, "alpha"); /* not one of the rig's */
    assert_int_equal(c.rejected_operator, 1);
    msg_state_t s = { .utime = 0, .seq = 0, .num_joints = 2, .position = { 0.1, 0.2 }, .velocity = { 0.5, 0 } };
    uint8_t buf[MSG_MAX_BYTES];
    int n = msg_state_encode(&s, buf, sizeof buf);
    controller_on_state(&c, buf, n, T0, 0);
    tick();
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
    operate(RIG_OPERATOR_T_ACTION_SELECT_LAW, "stiffness"); /* enabled, moving: refused */
    assert_int_equal(c.rejected_operator, 2);
    assert_string_equal(c.law->name, "cascade");
    s.seq = 1, s.utime = PERIOD, s.velocity[0] = 0.5e-3; /* at rest: bumpless switch */
    n = msg_state_encode(&s, buf, sizeof buf);
    controller_on_state(&c, buf, n, T0 + PERIOD, 0);
    tick();
    operate(RIG_OPERATOR_T_ACTION_SELECT_LAW, "stiffness");
    assert_string_equal(c.law->name, "stiffness");
    assert_true(c.hold_position[0] == 0.1 && c.hold_position[1] == 0.2);
    s.seq = 2, s.utime = 2 * PERIOD;
    n = msg_state_encode(&s, buf, sizeof buf);
    controller_on_state(&c, buf, n, T0 + 2 * PERIOD, 0);
    tick();
    controller_publish_status(&c);
    rig_status_t st = last_status();
    assert_string_equal(st.law, "stiffness");
    assert_int_equal(st.num_values, 4);
    assert_string_equal(st.value_name[1], "peak_torque");
    assert_true(st.value[1] == c.law->value[1] && st.value[1] > 0);
    rig_status_t_decode_cleanup(&st);
    operate(RIG_OPERATOR_T_ACTION_ESTOP, NULL);
    operate(RIG_OPERATOR_T_ACTION_SELECT_LAW, "cascade"); /* in ESTOP: refused */
    assert_int_equal(c.rejected_operator, 3);
    controller_close(&c);
}

/* State SEQ at position Q, sealed by FROM (another process's seal), as it would arrive. */
static void sealed_state(seal_t *from, int64_t seq, double q)
{
    msg_state_t s = { .utime = seq * PERIOD, .seq = seq, .num_joints = 1, .position = { q } };
    uint8_t buf[MSG_MAX_BYTES + SEAL_BYTES];
    int n = seal_append(from, c.ch_in[SEAL_CH_STATE], buf, msg_state_encode(&s, buf, MSG_MAX_BYTES), sizeof buf, 0);
    assert_true(n > SEAL_BYTES);
    fake_now = T0 + seq * PERIOD;
    controller_on_state(&c, buf, n, fake_now, s.utime + 50);
}

/* D10: a forged state for the next seq pre-empted the real one, and one with the seq answered
 * last was answered as a lockstep resend whatever it said. Now the controller answers the plant
 * it bound (the first heard after start or an enable) and refuses another's states, naming it;
 * and a state with the seq it answered last is a resend only when it is the same bytes. */
static void only_the_bound_plant_is_answered(void **unused)
{
    start_ok(R1, false, (const char *const[]){ "controller.start_enabled=true", NULL });
    seal_t a, b;
    char err[ERR_LEN];
    assert_int_equal(seal_init(&a, SEAL_PLANT, NULL, 1000000, err), 0);
    assert_int_equal(seal_init(&b, SEAL_PLANT, NULL, 1000000, err), 0);
    sealed_state(&a, 0, 0.0);
    tick();
    sealed_state(&a, 1, 0.0);
    tick();
    assert_int_equal(c.command.seq, 2);
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_ENABLED);
    /* another plant's state 2, 0.415 rad away: refused, named, nothing of it taken */
    sealed_state(&b, 2, 0.415);
    tick();
    assert_int_equal(c.command.seq, 2);
    assert_int_equal(c.rejected_state, 1);
    assert_int_equal(c.seal.refused[SEAL_CH_STATE][SEAL_FOREIGN], 1);
    assert_true(c.state.position[0] == 0.0);
    char name[SEAL_NAME_LEN];
    assert_string_equal(c.second_source, seal_sender_name(&b.self, name));
    seal_sender_name(&a.self, name);
    assert_string_equal(c.plant_name, name);
    /* "state 1 again", saying 1 rad: not the state answered, refused */
    sealed_state(&a, 1, 1.0);
    tick();
    assert_int_equal(c.rejected_state, 2);
    assert_int_equal(c.seal.refused[SEAL_CH_STATE][SEAL_MALFORMED], 1);
    assert_true(c.state.position[0] == 0.0);
    /* the real resend (same bytes, a new seal) is taken, and the plant's state 2 answered */
    sealed_state(&a, 1, 0.0);
    tick();
    assert_int_equal(c.rejected_state, 2);
    sealed_state(&a, 2, 0.0);
    tick();
    assert_int_equal(c.command.seq, 3);
    assert_int_equal(c.command.state_seq, 2);
    /* the status names both */
    rig_status_t st;
    controller_publish_status(&c);
    st = last_status();
    assert_string_equal(st.plant, c.plant_name);
    assert_string_equal(st.second_source, c.second_source);
    rig_status_t_decode_cleanup(&st);
    /* an operator's enable hands over: the next plant heard is bound */
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
    sealed_state(&b, 3, 0.0);
    tick();
    assert_int_equal(c.command.state_seq, 3);
    assert_string_equal(c.plant_name, seal_sender_name(&b.self, name));
    controller_close(&c);
}

static void sealed_record(seal_t *from, const msg_record_health_t *h)
{
    uint8_t buf[1024 + SEAL_BYTES];
    int n = seal_append(from, c.ch_in[SEAL_CH_RECORD], buf, msg_record_health_encode(h, buf, 1024), sizeof buf, 0);
    assert_true(n > SEAL_BYTES);
    controller_on_record(&c, buf, n);
}

/* Issue 13: the plant's and teleop's record health (RIG_RECORD) on RIG_STATUS, each the newest
 * of its sender, named as the seal says; another plant's and a malformed one refused. */
static void records_relayed_on_status(void **unused)
{
    /* record.* is the rig's section, not a law's: taken (the controller refused it as unknown) */
    start_ok(R1, false, (const char *const[]){ "record.ring_bytes=65536", NULL });
    seal_t plant, other_plant, teleop;
    char err[ERR_LEN], name[SEAL_NAME_LEN];
    assert_int_equal(seal_init(&plant, SEAL_PLANT, NULL, 1000000, err), 0);
    assert_int_equal(seal_init(&other_plant, SEAL_PLANT, NULL, 1000000, err), 0);
    assert_int_equal(seal_init(&teleop, SEAL_TELEOP, NULL, 1000000, err), 0);
    sealed_state(&plant, 0, 0.0); /* binds it */
    record_stats_t lost = { .events = 500,
                            .high_water = 4096,
                            .capacity = 4096,
                            .overflows = 3,
                            .lost_first_seq = 10,
                            .lost_last_seq = 12,
                            .lost_channel = "RIG_STATE",
                            .failed_at = -1,
                            .failed_seq = -1 };
    record_stats_t full = { .events = 80,
                            .high_water = 300,
                            .capacity = 1 << 20,
                            .lost_first_seq = -1,
                            .lost_last_seq = -1,
                            .write_errno = ENOSPC,
                            .write_error = "No space left on device",
                            .failed_at = 80,
                            .failed_channel = "RIG_PROBE_TARGET",
                            .failed_seq = 79,
                            .unwritten = 4 };
    msg_record_health_t h;
    msg_record_health(&h, &lost, "plant", 1000000);
    sealed_record(&plant, &h);
    msg_record_health(&h, &full, "teleop", 2000000);
    sealed_record(&teleop, &h);
    msg_record_health(&h, &full, "plant", 3000000);
    sealed_record(&other_plant, &h); /* not the bound plant's */
    assert_int_equal(c.seal.refused[SEAL_CH_RECORD][SEAL_FOREIGN], 1);
    static const uint8_t garbage[40] = { 1, 2, 3 };
    controller_on_record(&c, garbage, sizeof garbage);
    assert_int_equal(c.seal.refused[SEAL_CH_RECORD][SEAL_MALFORMED], 1);
    lost.overflows = 7, lost.lost_last_seq = 20; /* the plant's newer report replaces its older */
    msg_record_health(&h, &lost, "plant", 4000000);
    sealed_record(&plant, &h);
    controller_publish_status(&c);
    rig_status_t st = last_status();
    assert_int_equal(st.num_records, 2); /* no record of its own here (c.record NULL) */
    assert_string_equal(st.records[0].process, seal_sender_name(&plant.self, name));
    assert_true(st.records[0].overflows == 7 && st.records[0].overflow_first_seq == 10 &&
                st.records[0].overflow_last_seq == 20 && st.records[0].utime == 4000000);
    assert_string_equal(st.records[0].overflow_channel, "RIG_STATE");
    assert_string_equal(st.records[1].process, seal_sender_name(&teleop.self, name));
    assert_string_equal(st.records[1].write_error, strerror(ENOSPC));
    assert_string_equal(st.records[1].failed_channel, "RIG_PROBE_TARGET");
    assert_true(st.records[1].failed_seq == 79 && st.records[1].unwritten == 4);
    bool listed = false; /* RIG_RECORD's refusals are on the status too */
    for (int i = 0; i < st.num_refused; i++)
        if (!strcmp(st.refused[i].channel, "RIG_RECORD"))
            listed = st.refused[i].foreign == 1 && st.refused[i].malformed == 1;
    assert_true(listed);
    rig_status_t_decode_cleanup(&st);
    controller_close(&c);
}

static void refused_inputs_counted(void **unused)
{
    start_ok(R1, false, NULL);
    static const uint8_t garbage[12] = { 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12 };
    controller_on_state(&c, garbage, sizeof garbage, T0, 0);
    assert_int_equal(c.rejected_state, 1);
    assert_false(c.state_pending);
    controller_on_target(&c, garbage, sizeof garbage);
    target(0, -1, NAN); /* a non-finite position */
    assert_int_equal(c.rejected_target, 2);
    controller_on_operator(&c, garbage, sizeof garbage);
    assert_int_equal(c.rejected_operator, 1);
    controller_on_probe_target(&c, garbage, sizeof garbage);
    assert_int_equal(c.probe.count[PROBE_INVALID], 1);
    /* a state of another rig (two joints) or with a NaN: refused, and the controller faults */
    msg_state_t s = { .utime = 0, .seq = 0, .num_joints = 2 };
    uint8_t buf[MSG_MAX_BYTES];
    int n = msg_state_encode(&s, buf, sizeof buf);
    controller_on_state(&c, buf, n, T0, 0);
    tick();
    assert_int_equal(c.rejected_state, 2);
    assert_int_equal(c.command.seq, 0); /* not answered */
    assert_int_equal(c.modes.mode, RIG_STATUS_T_MODE_FAULT);
    assert_true(c.modes.fault & RIG_STATUS_T_FAULT_STATE_INVALID);
    state(0, NAN, 0, 0);
    tick();
    assert_int_equal(c.rejected_state, 3);
    /* all of it in RIG_STATUS (the probe's invalid ones count as refused targets) */
    controller_publish_status(&c);
    rig_status_t st = last_status();
    assert_int_equal(st.rejected_state, 3);
    assert_int_equal(st.rejected_target, 3);
    assert_int_equal(st.rejected_operator, 1);
    rig_status_t_decode_cleanup(&st);
    controller_close(&c);
}

/* A one-joint state of SEQ at UTIME, at rest at Q, received now. */
static void state_dated(int64_t seq, int64_t utime, double q)
{
    msg_state_t s = { .utime = utime, .seq = seq, .num_joints = 1, .position = { q } };
    uint8_t buf[MSG_MAX_BYTES];
    int n = msg_state_encode(&s, buf, sizeof buf);
    assert_true(n > 0);
    controller_on_state(&c, buf, n, fake_now, fake_now);
}

/* Issue 12, D9: a state whose utime or seq is at the int64 limits (or negative) overflowed the
 * lateness and last_seq + 1 (the UBSan build aborted): refused, counted as rejected_state, and
 * nothing of it kept (the state an enable holds is the last good one). Real time and lockstep. */
static void absurd_state_times_refused(void **unused)
{
    for (int lockstep = 0; lockstep < 2; lockstep++) {
        start_ok(R1, lockstep, NULL);
        fake_now = T0;
        state_dated(0, 0, 0.25);
        tick();
        assert_int_equal(c.command.seq, 1);
        const int64_t bad[] = { INT64_MAX, INT64_MIN, -1, INT64_MIN + 1, LIMIT_TIME_US + 1 };
        int refused = 0;
        for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
            state_dated(1, bad[i], 1.0); /* the utime */
            tick();
            state_dated(bad[i], PERIOD, 1.0); /* the seq */
            tick();
            refused += 2;
            if (c.rejected_state != refused)
                fail_msg("%s: utime or seq %lld: %lld refused, not %d", lockstep ? "lockstep" : "real time",
                         (long long)bad[i], (long long)c.rejected_state, refused);
        }
        state_dated(INT64_MAX, INT64_MAX, 1.0);
        tick();
        state_dated(INT64_MAX - 1, INT64_MAX, 1.0);
        tick();
        assert_int_equal(c.rejected_state, refused + 2);
        assert_int_equal(c.command.seq, 1); /* none answered */
        assert_int_equal(c.last_seq, 0);
        assert_float_equal(c.state.position[0], 0.25, 0);
        operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
        assert_float_equal(c.hold_position[0], 0.25, 0); /* not the refused 1.0 */
        fake_now += PERIOD;
        state_dated(1, PERIOD, 0.25); /* the plant's next goes on */
        tick();
        assert_int_equal(c.command.seq, 2);
        assert_int_equal(c.missed_states, 0);
        state_dated(LIMIT_TIME_US, LIMIT_TIME_US, 0.25); /* the limits themselves: answered */
        tick();
        assert_int_equal(c.command.seq, 3);
        assert_int_equal(c.missed_states, LIMIT_TIME_US - 2);
        assert_int_equal(c.rejected_state, refused + 2);
        controller_close(&c);
    }
}

/* Issue 12, D6: 80 RIG_JOINT_TARGETs dated INT64_MAX filled the queue, and the stream was refused
 * from then on (disable/enable did not clear it): refused (controller.max_lead_us), counted on
 * RIG_STATUS, and the stream's targets go on taking effect. D9 for RIG_PROBE_TARGET: an
 * unauthenticated one at INT64_MAX, then one with a lower seq (the restart test overflowed): the
 * first refused as invalid, the second taken. */
static void far_future_targets_refused(void **unused)
{
    start_ok(R1, false, NULL);
    fake_now = T0;
    state(0, 0, 0, 0);
    tick();
    for (int i = 0; i < 80; i++) target(INT64_MAX, -1, 0.5);
    target(cfg.controller.max_lead_us + 1, -1, 0.5); /* one past the lead */
    assert_int_equal(c.rejected_target, 81);
    operate(RIG_OPERATOR_T_ACTION_ENABLE, NULL);
    for (int k = 1; k <= 50; k++) {
        target(k * PERIOD + 10000, -1, 0.001 * k); /* a stream 10 ms ahead */
        state(k, 0, 0, 0);
        tick();
    }
    assert_int_equal(c.rejected_target, 81);
    assert_non_null(targets_at(&c.targets, 50 * PERIOD));
    assert_float_equal(c.targets.current.position[0], 0.040, 1e-12); /* sent at 40, due at 50 */
    rig_probe_target_t m = { .utime = INT64_MAX, .seq = 5, .theta = 1.5 };
    uint8_t buf[256];
    int n = rig_probe_target_t_encode(buf, 0, sizeof buf, &m);
    controller_on_probe_target(&c, buf, n);
    m.utime = 50 * PERIOD + 10000;
    m.seq = 1;
    n = rig_probe_target_t_encode(buf, 0, sizeof buf, &m);
    controller_on_probe_target(&c, buf, n);
    assert_int_equal(c.probe.count[PROBE_INVALID], 1);
    assert_int_equal(c.probe.count[PROBE_ACCEPTED], 1);
    controller_publish_status(&c);
    rig_status_t st = last_status();
    assert_int_equal(st.rejected_target, 82);
    rig_status_t_decode_cleanup(&st);
    controller_close(&c);
}

static int commands_received;
static msg_command_t received;
static void on_command(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    static seal_t rx; /* a bus without a key: the seal names the controller */
    seal_sender_t from;
    int len = seal_open(&rx, SEAL_CH_COMMAND, channel, rbuf->data, (int)rbuf->data_size, 0, &from);
    assert_int_equal(len, (int)rbuf->data_size - SEAL_BYTES);
    assert_int_equal(from.role, SEAL_CONTROLLER);
    assert_int_equal(msg_command_decode(&received, rbuf->data, len), 0);
    commands_received++;
}

/* On a bus: the command and the status reach their channels; the status on its period. */
static void on_memq(void **unused)
{
    start_ok(R1, false, (const char *const[]){ "controller.start_enabled=true", NULL });
    lcm_t *lcm = lcm_create("memq://");
    assert_non_null(lcm);
    controller_bus(&c, lcm, lcm, "CMD", "STATUS");
    lcm_subscribe(lcm, "CMD", on_command, NULL);
    for (int k = 0; k < 50; k++) {
        state(k, 0.01 * k, 0, 0);
        tick();
        while (lcm_handle_timeout(lcm, 0) > 0) {}
    }
    assert_int_equal(commands_received, 50);
    assert_int_equal(received.state_seq, 49);
    assert_int_equal(received.mode, RIG_COMMAND_T_MODE_VOLTAGE);
    assert_int_equal(c.status_seq, 3); /* at 0, 20 and 40 ms (status_period_us 20000) */
    controller_close(&c);
    lcm_destroy(lcm);
}

static void init_refuses(const char *rig, const char *const *sets, const char *expected)
{
    char err[ERR_LEN] = "";
    assert_int_equal(start(rig, false, sets, err), -1);
    if (!strstr(err, expected)) fail_msg("expected \"%s\" in \"%s\"", expected, err);
    assert_int_equal(c.num_laws, 0);
}

static void init_failures(void **unused)
{
    init_refuses(R1, (const char *const[]){ "controller.law=pid", NULL },
                 R1 ": controller.law = pid: unknown law (known: cascade stiffness alpha comanip probe)");
    init_refuses(R1, (const char *const[]){ "controller.law=alpha", NULL },
                 R1 ": controller.law = alpha: needs rig.model = flexarm (it is dcaxis)");
    init_refuses(R1, (const char *const[]){ "controller.law=comanip", NULL },
                 R1 ": controller.law = comanip: needs rig.model = twolink or penducobot (it is dcaxis)");
    init_refuses(R1, (const char *const[]){ "controller.laws=cascade,cascade,cascade,cascade", NULL },
                 R1 ": controller.laws = cascade,cascade,cascade,cascade: at most 4 laws");
    init_refuses(R1, (const char *const[]){ "controller.speed_loop=motor", NULL },
                 R1 ": controller.speed_loop = motor: expected controller or drive");
    init_refuses(R1, (const char *const[]){ "link.auth_key=/nonexistent/key", NULL }, "link.auth_key: ");
    init_refuses(R1, (const char *const[]){ "law.stiffness.damping=1", NULL }, "law.stiffness");
    /* and a controller refused once starts cleanly after */
    start_ok(R1, false, NULL);
    assert_int_equal(c.num_laws, 1);
    controller_close(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(state_in_command_out),
        cmocka_unit_test(lockstep_answers_the_states_seq),
        cmocka_unit_test(ready_waits_for_promised_targets),
        cmocka_unit_test(stale_state_faults),
        cmocka_unit_test(silent_plant_reported_while_targets_stream),
        cmocka_unit_test(frozen_controller_faults_on_waking),
        cmocka_unit_test(plant_lost_controller_faults),
        cmocka_unit_test(operator_modes_and_plant_faults),
        cmocka_unit_test(law_switch),
        cmocka_unit_test(refused_inputs_counted),
        cmocka_unit_test(absurd_state_times_refused),
        cmocka_unit_test(far_future_targets_refused),
        cmocka_unit_test(only_the_bound_plant_is_answered),
        cmocka_unit_test(records_relayed_on_status),
        cmocka_unit_test(on_memq),
        cmocka_unit_test(init_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
