/*
 * period_count: a QEMU TCG plugin that counts every instruction the firmware executes,
 * split into interrupt handlers and main-loop passes: the independent count the
 * firmware's own period profile (SysTick reads around its parts) is checked against
 * (scripts/period_count.py runs it; docs/src/firmware.md says what it found).
 *
 * Arguments (addresses in hex, from the ELF's symbols; period_count.py finds them):
 *   pass=ADDR     the first instruction of the main loop's pass (Station::pass): an
 *                 iteration of the loop runs from one execution of it to the next
 *   step=ADDR     an instruction executed only in a pass that steps a measurement (the
 *                 first of Node::control): such an iteration is a control period's pass
 *   work=ADDR     an instruction executed only in a pass that hands received bytes to
 *                 the node (the first of Node::next_frame_handled): such an iteration
 *                 that steps nothing (a piece of a frame) belongs to the next period
 *   enter=ADDR    the first instruction of an interrupt handler (repeat for each)
 *   leave=ADDR    a return instruction of a handler (repeat for each; every one of them
 *                 unconditional, which period_count.py checks in the disassembly)
 *   bad=ADDR      the first instruction of a handler whose returns cannot be marked (a
 *                 conditional return, a tail call): if it ever runs, the count is void,
 *                 and `out` says so (repeat for each)
 *   out=PATH      where the counts go
 *
 * Every instruction adds one to a counter inline (translated code, no call); only the
 * marked instructions call back. Inline additions are registered before the callbacks,
 * so a callback sees the count with its own instruction in it. A handler's instructions
 * run from its first instruction to its return, nested handlers included (counted once,
 * by the outermost); everything else is the main loop. For each iteration that stepped
 * a measurement, `out` gets one line: the main-loop instructions of that iteration and
 * of the iterations since the last such line that handed bytes to the node, and the
 * handler instructions since the last such line (the bytes of this measurement
 * received, the previous reply's bytes sent, the clock's wraps). Iterations that hand
 * nothing over (polling, a watchdog tick while no measurement is due) are not a
 * period's. The last line, if QEMU exits rather than being killed, is a summary.
 *
 * Written against QEMU's plugin API version 1 (QEMU 7.2, which Debian packages without
 * its plugin header): the declarations below are the subset of that header's C
 * interface this plugin uses.
 */
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef uint64_t qemu_plugin_id_t;
typedef struct qemu_info_t qemu_info_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t, struct qemu_plugin_tb *);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int, void *);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t, void *);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t, qemu_plugin_vcpu_tb_trans_cb_t);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *);
struct qemu_plugin_insn *qemu_plugin_tb_get_insn(const struct qemu_plugin_tb *, size_t);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn *);
void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn *, qemu_plugin_vcpu_udata_cb_t,
                                            enum qemu_plugin_cb_flags, void *);
void qemu_plugin_register_vcpu_insn_exec_inline(struct qemu_plugin_insn *, enum qemu_plugin_op,
                                                void *, uint64_t);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t, qemu_plugin_udata_cb_t, void *);
void qemu_plugin_outs(const char *);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

#define MAX_MARKS 32

enum mark { PASS, STEP, WORK, ENTER, LEAVE, BAD };

static uint64_t pass_addr, step_addr, work_addr;
static uint64_t enter_addr[MAX_MARKS], leave_addr[MAX_MARKS], bad_addr[MAX_MARKS];
static int n_enter, n_leave, n_bad;
static bool void_reported;
static FILE *out;

/* every instruction executed (the inline counter) */
static uint64_t total;
/* handler nesting, where the outermost began, and every handler instruction so far */
static int depth;
static uint64_t isr_from, isr_total;
/* the current iteration: where it began, the handler count then, whether it stepped */
static bool started;
static uint64_t iter_from, iter_isr_from;
static bool stepped, worked;
/* main-loop instructions of the iterations that handed bytes over since the last period */
static uint64_t pending_main;
/* handler instructions at the end of the last stepping iteration */
static uint64_t isr_reported;
/* the run's totals */
static uint64_t iterations, periods, period_main, period_isr;

static void on_mark(unsigned int vcpu, void *udata)
{
    (void)vcpu;
    enum mark m = (enum mark)(uintptr_t)udata;
    switch (m) {
    case BAD:
        if (!void_reported) {
            fprintf(out, "# void: a handler that cannot be counted ran\n");
            void_reported = true;
        }
        break;
    case ENTER:
        if (depth++ == 0) {
            isr_from = total - 1; /* the handler's first instruction is in `total` */
        }
        break;
    case LEAVE:
        if (depth > 0 && --depth == 0) {
            isr_total += total - isr_from; /* the return instruction included */
        }
        break;
    case STEP:
        if (depth == 0) {
            stepped = true;
        }
        break;
    case WORK:
        if (depth == 0) {
            worked = true;
        }
        break;
    case PASS:
        if (depth != 0) {
            break; /* a pass inside a handler (PendSV, time-triggered): not counted */
        }
        if (started) {
            uint64_t end = total - 1; /* this instruction begins the next iteration */
            uint64_t isr_in = isr_total - iter_isr_from;
            uint64_t main = end - iter_from - isr_in;
            iterations++;
            if (stepped) {
                uint64_t isr = isr_total - isr_reported;
                main += pending_main;
                fprintf(out, "%" PRIu64 " %" PRIu64 "\n", main, isr);
                periods++;
                period_main += main;
                period_isr += isr;
                isr_reported = isr_total;
                pending_main = 0;
            } else if (worked) {
                pending_main += main;
            }
        }
        started = true;
        stepped = false;
        worked = false;
        iter_from = total - 1;
        iter_isr_from = isr_total;
        break;
    }
}

static bool is_in(uint64_t a, const uint64_t *set, int n)
{
    for (int i = 0; i < n; i++) {
        if (set[i] == a) {
            return true;
        }
    }
    return false;
}

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    (void)id;
    size_t n = qemu_plugin_tb_n_insns(tb);
    for (size_t i = 0; i < n; i++) {
        struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
        uint64_t a = qemu_plugin_insn_vaddr(insn);
        qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &total, 1);
        if (a == pass_addr) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_mark, QEMU_PLUGIN_CB_NO_REGS,
                                                   (void *)(uintptr_t)PASS);
        }
        if (a == work_addr) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_mark, QEMU_PLUGIN_CB_NO_REGS,
                                                   (void *)(uintptr_t)WORK);
        }
        if (a == step_addr) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_mark, QEMU_PLUGIN_CB_NO_REGS,
                                                   (void *)(uintptr_t)STEP);
        }
        if (is_in(a, enter_addr, n_enter)) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_mark, QEMU_PLUGIN_CB_NO_REGS,
                                                   (void *)(uintptr_t)ENTER);
        }
        if (is_in(a, bad_addr, n_bad)) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_mark, QEMU_PLUGIN_CB_NO_REGS,
                                                   (void *)(uintptr_t)BAD);
        }
        if (is_in(a, leave_addr, n_leave)) {
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_mark, QEMU_PLUGIN_CB_NO_REGS,
                                                   (void *)(uintptr_t)LEAVE);
        }
    }
}

static void at_exit_cb(qemu_plugin_id_t id, void *udata)
{
    (void)id;
    (void)udata;
    fprintf(out, "# instructions %" PRIu64 " iterations %" PRIu64 " periods %" PRIu64
                 " main %" PRIu64 " handlers %" PRIu64 " in-handlers-at-exit %d\n",
            total, iterations, periods, period_main, period_isr, depth);
    fclose(out);
}

static bool parse_addr(const char *s, uint64_t *a)
{
    char *end = NULL;
    unsigned long long v = strtoull(s, &end, 16);
    if (end == s || *end != '\0') {
        return false;
    }
    *a = (uint64_t)v & ~(uint64_t)1; /* a Thumb symbol's address has bit 0 set */
    return true;
}

__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t id,
                                                               const qemu_info_t *info,
                                                               int argc, char **argv)
{
    (void)info;
    const char *path = NULL;
    bool have_pass = false, have_step = false, have_work = false;
    for (int i = 0; i < argc; i++) {
        const char *eq = strchr(argv[i], '=');
        if (eq == NULL) {
            fprintf(stderr, "period_count: argument `%s` is not key=value\n", argv[i]);
            return -1;
        }
        size_t k = (size_t)(eq - argv[i]);
        const char *v = eq + 1;
        uint64_t a = 0;
        if (k == 3 && strncmp(argv[i], "out", k) == 0) {
            path = v;
            continue;
        }
        if (!parse_addr(v, &a)) {
            fprintf(stderr, "period_count: `%s`: the value is not a hex address\n", argv[i]);
            return -1;
        }
        if (k == 4 && strncmp(argv[i], "pass", k) == 0) {
            pass_addr = a;
            have_pass = true;
        } else if (k == 4 && strncmp(argv[i], "step", k) == 0) {
            step_addr = a;
            have_step = true;
        } else if (k == 4 && strncmp(argv[i], "work", k) == 0) {
            work_addr = a;
            have_work = true;
        } else if (k == 5 && strncmp(argv[i], "enter", k) == 0 && n_enter < MAX_MARKS) {
            enter_addr[n_enter++] = a;
        } else if (k == 5 && strncmp(argv[i], "leave", k) == 0 && n_leave < MAX_MARKS) {
            leave_addr[n_leave++] = a;
        } else if (k == 3 && strncmp(argv[i], "bad", k) == 0 && n_bad < MAX_MARKS) {
            bad_addr[n_bad++] = a;
        } else {
            fprintf(stderr, "period_count: unknown or one too many argument `%s`\n", argv[i]);
            return -1;
        }
    }
    if (path == NULL || !have_pass || !have_step || !have_work || n_enter == 0 || n_leave == 0) {
        fprintf(stderr, "period_count: needs out=, pass=, step=, work= and at least one enter= "
                        "and leave=\n");
        return -1;
    }
    out = fopen(path, "w");
    if (out == NULL) {
        fprintf(stderr, "period_count: cannot write %s\n", path);
        return -1;
    }
    /* line by line: QEMU is killed at the end of a run, before any exit callback */
    setvbuf(out, NULL, _IOLBF, 0);
    qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
    qemu_plugin_register_atexit_cb(id, at_exit_cb, NULL);
    return 0;
}
