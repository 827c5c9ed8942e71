#!/usr/bin/env python3
"""30-digit values of the 2D acoustic pulse (docs/theory.md §9.5) for acoustic_pulse_test.cpp.

P(r, tau) = 2 int_0^inf exp(-q^2) J0(2 q r) cos(2 q tau) q dq
U(r, tau) = 2 int_0^inf exp(-q^2) J1(2 q r) sin(2 q tau) q dq

computed twice with mpmath: (1) these Hankel integrals with mpmath's Bessel functions, and
(2) without Bessel functions: J0(z) = (1/pi) int_0^pi cos(z cos th) dth, J1(z) = (1/pi)
int_0^pi sin th sin(z sin th) dth, and the q integral in closed form,
int_0^inf exp(-q^2) q cos(2 s q) dq = G(s) = 1/2 - s F(s) (F: Dawson's function), so
P = (1/pi) int_0^pi [G(r cos th + tau) + G(r cos th - tau)] dth and
U = (1/pi) int_0^pi sin th [G(r sin th - tau) - G(r sin th + tau)] dth.
Prints the C++ table with the difference of the two. Takes about 9 minutes.
"""
import mpmath as mp

mp.mp.dps = 30


def G(s):
    F = mp.sqrt(mp.pi) / 2 * mp.exp(-s * s) * mp.erfi(s)
    return mp.mpf(1) / 2 - s * F


def hankel(rho, tau):
    pts = mp.linspace(0, 9, 400)
    P = 2 * mp.quad(lambda q: mp.exp(-q * q) * mp.besselj(0, 2 * q * rho) * mp.cos(2 * q * tau) * q, pts)
    U = 2 * mp.quad(lambda q: mp.exp(-q * q) * mp.besselj(1, 2 * q * rho) * mp.sin(2 * q * tau) * q, pts)
    return P, U


def angle(rho, tau):
    th = mp.linspace(0, mp.pi, 40)
    P = mp.quad(lambda t: G(rho * mp.cos(t) + tau) + G(rho * mp.cos(t) - tau), th) / mp.pi
    U = mp.quad(lambda t: mp.sin(t) * (G(rho * mp.sin(t) - tau) - G(rho * mp.sin(t) + tau)), th) / mp.pi
    return P, U


for rho in ['0', '0.3', '1', '2.5', '5', '12']:
    for tau in ['0', '0.5', '1', '3', '8', '20']:
        r, t = mp.mpf(rho), mp.mpf(tau)
        P1, U1 = hankel(r, t)
        P2, U2 = angle(r, t)
        d = max(abs(P1 - P2), abs(U1 - U2))
        print("    {%s, %s, %s, %s},  // |hankel - angle| = %s" % (rho, tau, mp.nstr(P2, 20), mp.nstr(U2, 20), mp.nstr(d, 3)))
