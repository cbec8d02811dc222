#include "tinydsm/program.hpp"

#include "tinydsm/fixed.hpp"

namespace tinydsm {

ProgramError program_eval(const ProgramOp* code, uint32_t n, const int32_t* obs, uint32_t n_obs,
                          const int32_t* t, uint32_t n_t, int32_t* out) {
    if (n == 0) {
        return ProgramError::EMPTY;
    }
    if (n > PROGRAM_MAX_NODES) {
        return ProgramError::TOO_LONG;
    }
    int64_t stack[PROGRAM_MAX_NODES];
    uint32_t sp = 0;
    for (uint32_t i = 0; i < n; ++i) {
        const int32_t arg = code[i].arg;
        const Op op = static_cast<Op>(code[i].op);
        if (op == Op::obs || op == Op::t || op == Op::cnst) {  // a leaf: push (sp < n <= the depth)
            if (op != Op::cnst && (arg < 0 || static_cast<uint32_t>(arg) >= (op == Op::obs ? n_obs : n_t))) {
                return ProgramError::FIELD;
            }
            stack[sp++] = op == Op::obs ? obs[arg] : op == Op::t ? t[arg] : arg;
            continue;
        }
        const bool binary = op == Op::add || op == Op::sub || op == Op::min || op == Op::max;
        if (sp < (binary ? 2u : 1u)) {
            return ProgramError::STACK;
        }
        int64_t& a = stack[sp - (binary ? 2 : 1)];
        const int64_t b = binary ? stack[sp - 1] : 0;
        switch (op) {
            case Op::neg: a = -a; break;
            case Op::abs: a = a < 0 ? -a : a; break;
            case Op::add: a += b; break;
            case Op::sub: a -= b; break;
            case Op::min: a = b < a ? b : a; break;
            case Op::max: a = b > a ? b : a; break;
            case Op::mul:  // (a k + 2^15) >> 16: an arithmetic shift of the int64, as the model's
                a = (a * arg + (static_cast<int64_t>(1) << 15)) >> 16;
                break;
            case Op::div:
                if (arg == 0) {
                    return ProgramError::BAD_OP;
                }
                a = div_round_away(a * Q16_ONE, arg);
                break;
            case Op::shr:
            case Op::shl:
                if (arg < 0 || arg > 31) {
                    return ProgramError::BAD_OP;
                }
                a = op == Op::shr ? a >> arg : a * (static_cast<int64_t>(1) << arg);
                break;
            default:
                return ProgramError::BAD_OP;
        }
        if (a > Q16_MAX || a < Q16_MIN) {  // beyond an admitted expression: keep later nodes in int64
            a = a > Q16_MAX ? Q16_MAX : Q16_MIN;
        }
        sp -= binary ? 1 : 0;
    }
    if (sp != 1) {
        return ProgramError::STACK;
    }
    *out = static_cast<int32_t>(stack[0]);
    return ProgramError::OK;
}

}  // namespace tinydsm
