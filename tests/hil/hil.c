/*
 * inclino HIL harness: runs the real StandardFirmata firmware as an Arduino Uno in simavr, with
 * an emulated MPU6050 at 0x68 on the TWI bus that plays back a table of raw samples, and
 * reports the servo pulse widths on D9/D10.
 *
 * This file links libsimavr (GPL-3), so it is GPL-3 itself; it is a test tool only, not part of
 * the inclino crates. Build:
 *   gcc -O2 -o hil hil.c -I/usr/include/simavr -I/usr/include/simavr/parts \
 *       -lsimavrparts -lsimavr -lutil -lpthread -lm
 * Run:
 *   ./hil [-s speed] [-r playback_rate_hz] -p playback.csv StandardFirmata.hex
 * playback.csv: one line per sample, "ax,ay,az,gx,gy,gz[,temp]" as int16 LSB (±2 g, ±250 °/s;
 * TEMP_OUT, 340 LSB/°C from 36.53 °C at 0; without it 25 °C).
 * stdout (line-buffered): "pty <path>", then "latch <sim_time_s> <index>" for every 14-byte
 * burst the firmware starts reading, and "servo <pin> <sim_time_s> <width_us>" for every pulse.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdint.h>
#include <unistd.h>
#include <time.h>
#include <libgen.h>

#include "sim_avr.h"
#include "sim_hex.h"
#include "sim_time.h"
#include "avr_twi.h"
#include "avr_ioport.h"
#include "avr_extint.h"
#include "sim_cycle_timers.h"
#include "uart_pty.h"

static avr_t *avr;
static uart_pty_t uart_pty;
static avr_irq_t *twi_irqs;

static uint8_t regs[128];
static int selected;      /* address byte (with R/W) while selected, else 0 */
static int reg_phase;     /* next written byte is the register pointer */
static uint8_t ptr;
static int16_t (*table)[7];
static long table_len;
static double playback_rate = 100.0;
static double speed = 1.0;

static double sim_time(void) { return (double)avr->cycle / (double)avr->frequency; }

static void latch_sample(void) {
    long i = (long)(sim_time() * playback_rate);
    if (i >= table_len) i = table_len - 1;
    if (i < 0) i = 0;
    int16_t *s = table[i];
    int16_t vals[7] = { s[0], s[1], s[2], s[6], s[3], s[4], s[5] };
    if (regs[0x6B] & 0x40) { memset(vals, 0, sizeof vals); } /* asleep: zeros */
    for (int k = 0; k < 7; k++) {
        regs[0x3B + 2 * k] = (uint8_t)((uint16_t)vals[k] >> 8);
        regs[0x3C + 2 * k] = (uint8_t)((uint16_t)vals[k] & 0xFF);
    }
    printf("latch %.6f %ld\n", sim_time(), i);
}

static int writable(uint8_t r) { return !(r >= 0x3B && r <= 0x60) && r != 0x75; }

static void twi_hook(struct avr_irq_t *irq, uint32_t value, void *param) {
    avr_twi_msg_irq_t v;
    v.u.v = value;
    if (v.u.twi.msg & TWI_COND_STOP) selected = 0;
    if (v.u.twi.msg & TWI_COND_START) {
        selected = 0;
        if ((v.u.twi.addr >> 1) == 0x68) {
            selected = v.u.twi.addr;
            reg_phase = !(v.u.twi.addr & 1);
            if ((v.u.twi.addr & 1) && ptr == 0x3B) latch_sample();
            avr_raise_irq(twi_irqs + TWI_IRQ_INPUT, avr_twi_irq_msg(TWI_COND_ACK, selected, 1));
        }
    }
    if (!selected) return;
    if (v.u.twi.msg & TWI_COND_WRITE) {
        avr_raise_irq(twi_irqs + TWI_IRQ_INPUT, avr_twi_irq_msg(TWI_COND_ACK, selected, 1));
        uint8_t d = v.u.twi.data;
        if (reg_phase) {
            ptr = d & 0x7F;
            reg_phase = 0;
        } else {
            if (ptr == 0x6B && (d & 0x80)) { regs[0x6B] = 0x40; }
            else if (writable(ptr)) regs[ptr] = d;
            ptr = (ptr + 1) & 0x7F;
        }
    }
    if (v.u.twi.msg & TWI_COND_READ) {
        uint8_t d = regs[ptr];
        ptr = (ptr + 1) & 0x7F;
        avr_raise_irq(twi_irqs + TWI_IRQ_INPUT, avr_twi_irq_msg(TWI_COND_READ, selected, d));
    }
}

static uint64_t rise[2];
static void pin_hook(struct avr_irq_t *irq, uint32_t value, void *param) {
    int idx = (int)(intptr_t)param; /* 0: D9, 1: D10 */
    if (value) {
        rise[idx] = avr->cycle;
    } else if (rise[idx]) {
        double us = (double)(avr->cycle - rise[idx]) * 1e6 / (double)avr->frequency;
        printf("servo %d %.6f %.1f\n", idx == 0 ? 9 : 10, sim_time(), us);
        rise[idx] = 0;
    }
}

/* D8 (PB0), the tilt alarm's pin: every change of level. */
static void alarm_pin_hook(struct avr_irq_t *irq, uint32_t value, void *param) {
    printf("pin 8 %.6f %u\n", sim_time(), value ? 1u : 0u);
}

static struct timespec wall0;
static double sim0;
static avr_cycle_count_t throttle(struct avr_t *a, avr_cycle_count_t when, void *param) {
    if (speed > 0) {
        struct timespec now;
        clock_gettime(CLOCK_MONOTONIC, &now);
        double wall = (now.tv_sec - wall0.tv_sec) + (now.tv_nsec - wall0.tv_nsec) * 1e-9;
        double ahead = (sim_time() - sim0) / speed - wall;
        if (ahead > 0.0005) {
            struct timespec d = { (time_t)ahead, (long)((ahead - (time_t)ahead) * 1e9) };
            nanosleep(&d, NULL);
        } else if (ahead < -0.05) {
            /* Behind (host hiccup): forgive the debt rather than burst to catch up. */
            wall0 = now;
            sim0 = sim_time();
        }
    }
    return when + avr_usec_to_cycles(a, 1000);
}

static int load_table(const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) { perror(path); return -1; }
    long cap = 1024;
    table = malloc(cap * sizeof *table);
    int a[7];
    char line[256];
    while (fgets(line, sizeof line, f)) {
        a[6] = -3920; /* 25 °C */
        if (sscanf(line, "%d,%d,%d,%d,%d,%d,%d", &a[0], &a[1], &a[2], &a[3], &a[4], &a[5], &a[6]) < 6)
            break;
        if (table_len == cap) { cap *= 2; table = realloc(table, cap * sizeof *table); }
        for (int k = 0; k < 7; k++) table[table_len][k] = (int16_t)a[k];
        table_len++;
    }
    fclose(f);
    return table_len > 0 ? 0 : -1;
}

int main(int argc, char **argv) {
    const char *playback = NULL;
    int opt;
    while ((opt = getopt(argc, argv, "s:r:p:")) != -1) {
        if (opt == 's') speed = atof(optarg);
        else if (opt == 'r') playback_rate = atof(optarg);
        else if (opt == 'p') playback = optarg;
    }
    if (optind >= argc || !playback) {
        fprintf(stderr, "usage: %s [-s speed] [-r rate] -p playback.csv firmware.hex\n", argv[0]);
        return 2;
    }
    setvbuf(stdout, NULL, _IOLBF, 0);
    if (load_table(playback)) { fprintf(stderr, "cannot read %s\n", playback); return 2; }
    uint32_t size, base;
    uint8_t *code = read_ihex_file(argv[optind], &size, &base);
    if (!code) { fprintf(stderr, "cannot read %s\n", argv[optind]); return 2; }
    avr = avr_make_mcu_by_name("atmega328p");
    if (!avr) { fprintf(stderr, "no atmega328p in simavr\n"); return 2; }
    avr_init(avr);
    avr->frequency = 16000000;
    /* simavr 1.6 polls level-triggered INT0/INT1 every cycle while D2/D3 are low. */
    avr_extint_set_strict_lvl_trig(avr, 0, 0);
    avr_extint_set_strict_lvl_trig(avr, 1, 0);
    memcpy(avr->flash + base, code, size);
    free(code);
    avr->pc = base;
    avr->codeend = avr->flashend;

    memset(regs, 0, sizeof regs);
    regs[0x6B] = 0x40;
    regs[0x75] = 0x68;
    static const char *names[] = { "twi.in", "twi.out" };
    twi_irqs = avr_alloc_irq(&avr->irq_pool, 0, 2, names);
    avr_irq_register_notify(twi_irqs + TWI_IRQ_OUTPUT, twi_hook, NULL);
    avr_connect_irq(twi_irqs + TWI_IRQ_INPUT, avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT));
    avr_connect_irq(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), twi_irqs + TWI_IRQ_OUTPUT);

    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 0), alarm_pin_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 1), pin_hook, (void *)(intptr_t)0);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 2), pin_hook, (void *)(intptr_t)1);

    uart_pty_init(avr, &uart_pty);
    uart_pty_connect(&uart_pty, '0');
    printf("pty %s\n", uart_pty.port[0].slavename);

    clock_gettime(CLOCK_MONOTONIC, &wall0);
    sim0 = 0;
    avr_cycle_timer_register_usec(avr, 1000, throttle, NULL);
    for (;;) {
        int state = avr_run(avr);
        if (state == cpu_Done || state == cpu_Crashed) break;
    }
    fprintf(stderr, "simulation stopped (state)\n");
    _exit(0);
}
