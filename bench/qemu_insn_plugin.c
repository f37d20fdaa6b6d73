/* qemu-user TCG plugin of tools/instruction_counts.py: counts executed guest instructions and
 * writes the count at every entry of the marker function (cms_insn_mark of insn_count.cpp).
 *
 * Build (host compiler; Debian's qemu-user exports the plugin API but ships no header and no
 * plugins, so the few declarations used are written out below, API version 1 as in QEMU 7.2):
 *   cc -shared -fPIC -O2 -o libcms_insn.so bench/qemu_insn_plugin.c
 * Run: qemu-aarch64 -plugin ./libcms_insn.so,mark=cms_insn_mark,out=FILE[,lines=on] PROGRAM ...
 * FILE gets one line per marker entry, "<instructions> <long-latency> <code lines> <data lines>":
 * the two counters as they stood before the marker's first instruction (differences of
 * consecutive lines are the instructions between two marks), then the numbers of distinct
 * 64-byte code and data lines touched since the previous mark (with lines=on; 0 otherwise): what
 * a cycle needs from memory when it starts with a cold cache. Every instruction gets an inline add in the translated code
 * (not one add per block), so a block left early (a fault, a syscall) is still counted exactly.
 * `long-latency` counts divides and square roots (by mnemonic, from qemu's disassembler), the
 * instructions an in-order core pays tens of cycles for. */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* --- the QEMU plugin API as exported by qemu-user 7.2 (plugin API version 1) --- */
typedef uint64_t qemu_plugin_id_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
struct qemu_info_t;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS = 0 };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 = 0 };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb* tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void* userdata);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void* userdata);
typedef uint32_t qemu_plugin_meminfo_t;
enum qemu_plugin_mem_rw { QEMU_PLUGIN_MEM_RW = 3 };
typedef void (*qemu_plugin_vcpu_mem_cb_t)(unsigned int vcpu_index, qemu_plugin_meminfo_t info, uint64_t vaddr,
                                          void* userdata);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_insn_exec_inline(struct qemu_plugin_insn* insn, enum qemu_plugin_op op, void* ptr,
                                                uint64_t imm);
void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn* insn, qemu_plugin_vcpu_udata_cb_t cb,
                                            enum qemu_plugin_cb_flags flags, void* userdata);
void qemu_plugin_register_vcpu_tb_exec_cb(struct qemu_plugin_tb* tb, qemu_plugin_vcpu_udata_cb_t cb,
                                          enum qemu_plugin_cb_flags flags, void* userdata);
void qemu_plugin_register_vcpu_mem_cb(struct qemu_plugin_insn* insn, qemu_plugin_vcpu_mem_cb_t cb,
                                      enum qemu_plugin_cb_flags flags, enum qemu_plugin_mem_rw rw, void* userdata);
size_t qemu_plugin_insn_size(const struct qemu_plugin_insn* insn);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void* userdata);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb* tb);
uint64_t qemu_plugin_tb_vaddr(const struct qemu_plugin_tb* tb);
struct qemu_plugin_insn* qemu_plugin_tb_get_insn(const struct qemu_plugin_tb* tb, size_t idx);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn* insn);
const char* qemu_plugin_insn_symbol(const struct qemu_plugin_insn* insn);
char* qemu_plugin_insn_disas(const struct qemu_plugin_insn* insn);
__attribute__((visibility("default"))) int qemu_plugin_version = 1;
/* --- end of the API --- */

static uint64_t insns;   /* every executed guest instruction */
static uint64_t slow;    /* of which divides and square roots */
static FILE* out;
static const char* mark = "cms_insn_mark";
static uint64_t marks;
static int lines_on;

/* Distinct cache lines since the last mark: open addressing over line numbers, emptied at
 * each mark through the list of used slots. A cycle touches a few hundred lines. */
enum { kSlots = 1 << 16 };
struct line_set {
  uint64_t key[kSlots]; /* line number + 1; 0 = empty */
  uint32_t used[kSlots];
  uint32_t n;
};
static struct line_set code_lines, data_lines;

static void line_add(struct line_set* s, uint64_t line) {
  if (s->n >= kSlots / 2) return; /* saturated: the count reads kSlots / 2, far beyond a cycle */
  uint32_t h = (uint32_t)((line * 0x9E3779B97F4A7C15ULL) >> 48);
  while (s->key[h] != 0) {
    if (s->key[h] == line + 1) return;
    h = (h + 1) & (kSlots - 1);
  }
  s->key[h] = line + 1;
  s->used[s->n++] = h;
}

static uint32_t line_take(struct line_set* s) {
  const uint32_t n = s->n;
  for (uint32_t i = 0; i < n; ++i) s->key[s->used[i]] = 0;
  s->n = 0;
  return n;
}

struct tb_range {
  uint64_t first_line, last_line;
};

static void on_tb(unsigned int vcpu, void* udata) {
  (void)vcpu;
  const struct tb_range* r = udata;
  for (uint64_t l = r->first_line; l <= r->last_line; ++l) line_add(&code_lines, l);
}

static void on_mem(unsigned int vcpu, qemu_plugin_meminfo_t info, uint64_t vaddr, void* udata) {
  (void)vcpu;
  (void)info;
  (void)udata;
  line_add(&data_lines, vaddr >> 6); /* an access spanning two lines counts its first only */
}

/* Divide / square root, integer or floating point, scalar or vector: aarch64 fdiv fsqrt sdiv udiv
 * frsqrte is not one (an estimate, pipelined); x86 div idiv divsd divpd sqrtsd vdivsd ...; arm vdiv
 * vsqrt. Matched on the mnemonic, the first word of qemu's disassembly. */
static int is_long_latency(const char* disas) {
  static const char* const kPrefix[] = {"fdiv", "fsqrt", "sdiv", "udiv", "div", "idiv", "sqrt",
                                        "vdiv", "vsqrt", NULL};
  if (disas == NULL) return 0;
  while (*disas == ' ' || *disas == '\t') ++disas;
  for (int i = 0; kPrefix[i] != NULL; ++i) {
    if (strncmp(disas, kPrefix[i], strlen(kPrefix[i])) == 0) return 1;
  }
  return 0;
}

static void on_mark(unsigned int vcpu, void* udata) {
  (void)vcpu;
  (void)udata;
  ++marks;
  const uint32_t c = line_take(&code_lines);
  const uint32_t d = line_take(&data_lines);
  fprintf(out, "%llu %llu %u %u\n", (unsigned long long)insns, (unsigned long long)slow, c, d);
}

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb* tb) {
  (void)id;
  const size_t n = qemu_plugin_tb_n_insns(tb);
  if (lines_on && n > 0) {
    struct qemu_plugin_insn* last = qemu_plugin_tb_get_insn(tb, n - 1);
    struct tb_range* r = malloc(sizeof *r); /* lives as long as the translation: never freed */
    r->first_line = qemu_plugin_tb_vaddr(tb) >> 6;
    r->last_line = (qemu_plugin_insn_vaddr(last) + qemu_plugin_insn_size(last) - 1) >> 6;
    qemu_plugin_register_vcpu_tb_exec_cb(tb, on_tb, QEMU_PLUGIN_CB_NO_REGS, r);
  }
  for (size_t i = 0; i < n; ++i) {
    struct qemu_plugin_insn* insn = qemu_plugin_tb_get_insn(tb, i);
    /* The marker is entered by calls only, so its entry is always the start of a block. */
    if (i == 0) {
      const char* sym = qemu_plugin_insn_symbol(insn);
      if (sym != NULL && strcmp(sym, mark) == 0 && qemu_plugin_insn_vaddr(insn) == qemu_plugin_tb_vaddr(tb)) {
        qemu_plugin_register_vcpu_insn_exec_cb(insn, on_mark, QEMU_PLUGIN_CB_NO_REGS, NULL);
      }
    }
    qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &insns, 1);
    if (lines_on) qemu_plugin_register_vcpu_mem_cb(insn, on_mem, QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_MEM_RW, NULL);
    char* d = qemu_plugin_insn_disas(insn);
    if (is_long_latency(d)) qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &slow, 1);
    free(d);
  }
}

static void on_atexit(qemu_plugin_id_t id, void* udata) {
  (void)id;
  (void)udata;
  fprintf(out, "total %llu %llu marks %llu\n", (unsigned long long)insns, (unsigned long long)slow,
          (unsigned long long)marks);
  fclose(out);
}

__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t id, const struct qemu_info_t* info,
                                                               int argc, char** argv) {
  (void)info;
  const char* path = NULL;
  for (int i = 0; i < argc; ++i) {
    if (strncmp(argv[i], "mark=", 5) == 0) mark = argv[i] + 5;
    if (strncmp(argv[i], "out=", 4) == 0) path = argv[i] + 4;
    if (strcmp(argv[i], "lines=on") == 0) lines_on = 1;
  }
  if (path == NULL) {
    fprintf(stderr, "libcms_insn: no out=FILE argument (-plugin libcms_insn.so,mark=SYMBOL,out=FILE)\n");
    return 1;
  }
  out = fopen(path, "w");
  if (out == NULL) {
    fprintf(stderr, "libcms_insn: cannot write %s\n", path);
    return 1;
  }
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
  qemu_plugin_register_atexit_cb(id, on_atexit, NULL);
  return 0;
}
