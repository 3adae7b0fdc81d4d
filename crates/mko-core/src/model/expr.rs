//! Small arithmetic expressions of coordinates, for dependencies such as the scapula on its
//! thorax ellipsoid: `-0.07 * cos(q[J5]) * cos(q[J4])`.
//!
//! Grammar: numbers, variables `q[NAME]` (or a bare `NAME` that is not a function), `+ - * / ^`,
//! unary minus, parentheses, and the functions `sin cos tan asin acos atan exp log sqrt abs`.
//! The expression is compiled to postfix code and evaluated with forward-mode derivatives on a
//! fixed-size stack, so evaluation never allocates.

/// Most distinct variables an expression may reference.
pub const MAX_ARGS: usize = 6;
/// Deepest evaluation stack an expression may need.
pub const MAX_STACK: usize = 32;
/// Deepest nesting an expression may have (brackets, calls, signs and powers; far beyond what
/// a model's kinematics write): deeper text is refused as it is parsed, before the recursion
/// can exhaust the stack.
pub const MAX_NESTING: usize = 64;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Const(f64),
    Var(usize),
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Neg,
    Call(Func),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Func {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Exp,
    Log,
    Sqrt,
    Abs,
}

impl Func {
    fn from_name(s: &str) -> Option<Func> {
        Some(match s {
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "asin" => Func::Asin,
            "acos" => Func::Acos,
            "atan" => Func::Atan,
            "exp" => Func::Exp,
            "log" => Func::Log,
            "sqrt" => Func::Sqrt,
            "abs" => Func::Abs,
            _ => return None,
        })
    }
    /// Value and derivative at `x`.
    fn apply(self, x: f64) -> (f64, f64) {
        match self {
            Func::Sin => (x.sin(), x.cos()),
            Func::Cos => (x.cos(), -x.sin()),
            Func::Tan => {
                let t = x.tan();
                (t, 1.0 + t * t)
            }
            Func::Asin => (x.asin(), 1.0 / (1.0 - x * x).sqrt()),
            Func::Acos => (x.acos(), -1.0 / (1.0 - x * x).sqrt()),
            Func::Atan => (x.atan(), 1.0 / (1.0 + x * x)),
            Func::Exp => {
                let e = x.exp();
                (e, e)
            }
            Func::Log => (x.ln(), 1.0 / x),
            Func::Sqrt => {
                let s = x.sqrt();
                (s, 0.5 / s)
            }
            Func::Abs => (x.abs(), if x >= 0.0 { 1.0 } else { -1.0 }),
        }
    }
}

/// A compiled expression; variables are numbered in order of first appearance.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    code: Vec<Op>,
    source: String,
    nvars: usize,
}

#[derive(Clone, Copy)]
struct Dual {
    v: f64,
    d: [f64; MAX_ARGS],
}

impl Dual {
    const ZERO: Dual = Dual { v: 0.0, d: [0.0; MAX_ARGS] };
}

impl Expr {
    /// Parses `src`; returns the expression and the variable names in argument order.
    pub fn parse(src: &str) -> Result<(Expr, Vec<String>), String> {
        let tokens = tokenize(src)?;
        let mut p = Parser { tokens, pos: 0, code: Vec::new(), vars: Vec::new(), depth: 0 };
        p.expr()?;
        if p.pos != p.tokens.len() {
            return Err(format!("unexpected `{}` in `{src}`", p.tokens[p.pos].text()));
        }
        if p.vars.len() > MAX_ARGS {
            return Err(format!("at most {MAX_ARGS} distinct coordinates, found {}", p.vars.len()));
        }
        let depth = stack_depth(&p.code);
        if depth > MAX_STACK {
            return Err(format!("expression too deep (stack {depth} > {MAX_STACK})"));
        }
        let nvars = p.vars.len();
        Ok((Expr { code: p.code, source: src.trim().to_string(), nvars }, p.vars))
    }

    /// The source text.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Number of variables.
    pub fn arity(&self) -> usize {
        self.nvars
    }

    /// Value at `x` (one entry per variable); writes `d value / d x_k` into `grad[k]`.
    pub fn eval(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        let mut stack = [Dual::ZERO; MAX_STACK];
        let mut sp = 0usize;
        let n = self.nvars;
        for op in &self.code {
            match *op {
                Op::Const(c) => {
                    stack[sp] = Dual { v: c, d: [0.0; MAX_ARGS] };
                    sp += 1;
                }
                Op::Var(k) => {
                    let mut d = [0.0; MAX_ARGS];
                    d[k] = 1.0;
                    stack[sp] = Dual { v: x[k], d };
                    sp += 1;
                }
                Op::Neg => {
                    let a = &mut stack[sp - 1];
                    a.v = -a.v;
                    for i in 0..n {
                        a.d[i] = -a.d[i];
                    }
                }
                Op::Call(f) => {
                    let a = &mut stack[sp - 1];
                    let (v, dv) = f.apply(a.v);
                    a.v = v;
                    for i in 0..n {
                        a.d[i] *= dv;
                    }
                }
                Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Pow => {
                    let b = stack[sp - 1];
                    let a = &mut stack[sp - 2];
                    sp -= 1;
                    match *op {
                        Op::Add => {
                            a.v += b.v;
                            for i in 0..n {
                                a.d[i] += b.d[i];
                            }
                        }
                        Op::Sub => {
                            a.v -= b.v;
                            for i in 0..n {
                                a.d[i] -= b.d[i];
                            }
                        }
                        Op::Mul => {
                            for i in 0..n {
                                a.d[i] = a.d[i] * b.v + a.v * b.d[i];
                            }
                            a.v *= b.v;
                        }
                        Op::Div => {
                            let inv = 1.0 / b.v;
                            let q = a.v * inv;
                            for i in 0..n {
                                a.d[i] = (a.d[i] - q * b.d[i]) * inv;
                            }
                            a.v = q;
                        }
                        _ => {
                            // a^b = exp(b ln a); d = a^b (b' ln a + b a'/a)
                            let p = a.v.powf(b.v);
                            let constant_exponent = b.d[..n].iter().all(|&g| g == 0.0);
                            for i in 0..n {
                                let base_term = if a.d[i] == 0.0 { 0.0 } else { b.v * a.v.powf(b.v - 1.0) * a.d[i] };
                                let exp_term =
                                    if constant_exponent || b.d[i] == 0.0 { 0.0 } else { p * a.v.ln() * b.d[i] };
                                a.d[i] = base_term + exp_term;
                            }
                            a.v = p;
                        }
                    }
                }
            }
        }
        let top = stack[0];
        grad[..n].copy_from_slice(&top.d[..n]);
        top.v
    }
}

fn stack_depth(code: &[Op]) -> usize {
    let mut d = 0usize;
    let mut max = 0;
    for op in code {
        match op {
            Op::Const(_) | Op::Var(_) => d += 1,
            Op::Neg | Op::Call(_) => {}
            _ => d -= 1,
        }
        max = max.max(d);
    }
    max
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Var(String),
    Sym(char),
}

impl Tok {
    fn text(&self) -> String {
        match self {
            Tok::Num(x) => x.to_string(),
            Tok::Ident(s) => s.clone(),
            Tok::Var(s) => format!("q[{s}]"),
            Tok::Sym(c) => c.to_string(),
        }
    }
}

fn tokenize(src: &str) -> Result<Vec<Tok>, String> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || (c == '.' && i + 1 < chars.len() && chars[i + 1].is_ascii_digit()) {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    i = j;
                    while i < chars.len() && chars[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let s: String = chars[start..i].iter().collect();
            out.push(Tok::Num(s.parse().map_err(|_| format!("bad number `{s}`"))?));
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_' || chars[i] == '.') {
                i += 1;
            }
            let s: String = chars[start..i].iter().collect();
            // q[NAME]
            let mut j = i;
            while j < chars.len() && chars[j].is_whitespace() {
                j += 1;
            }
            if s == "q" && j < chars.len() && chars[j] == '[' {
                let close = chars[j..].iter().position(|&c| c == ']').ok_or("unclosed `q[`")? + j;
                let name: String = chars[j + 1..close].iter().collect::<String>().trim().to_string();
                if name.is_empty() {
                    return Err("empty coordinate name in `q[]`".into());
                }
                out.push(Tok::Var(name));
                i = close + 1;
            } else {
                out.push(Tok::Ident(s));
            }
        } else if "+-*/^()".contains(c) {
            out.push(Tok::Sym(c));
            i += 1;
        } else {
            return Err(format!("unexpected character `{c}`"));
        }
    }
    if out.is_empty() {
        return Err("empty expression".into());
    }
    Ok(out)
}

struct Parser {
    tokens: Vec<Tok>,
    pos: usize,
    code: Vec<Op>,
    vars: Vec<String>,
    /// How many `unary` calls are open: every nesting (brackets, calls, signs, powers) passes
    /// through one, and this bounds the recursion.
    depth: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Tok> {
        self.tokens.get(self.pos)
    }
    fn eat(&mut self, c: char) -> bool {
        if self.peek() == Some(&Tok::Sym(c)) {
            self.pos += 1;
            true
        } else {
            false
        }
    }
    fn expr(&mut self) -> Result<(), String> {
        self.term()?;
        loop {
            if self.eat('+') {
                self.term()?;
                self.code.push(Op::Add);
            } else if self.eat('-') {
                self.term()?;
                self.code.push(Op::Sub);
            } else {
                return Ok(());
            }
        }
    }
    fn term(&mut self) -> Result<(), String> {
        self.unary()?;
        loop {
            if self.eat('*') {
                self.unary()?;
                self.code.push(Op::Mul);
            } else if self.eat('/') {
                self.unary()?;
                self.code.push(Op::Div);
            } else {
                return Ok(());
            }
        }
    }
    fn unary(&mut self) -> Result<(), String> {
        // (the outermost operand is depth 1: n brackets or signs around it, depth n + 1)
        if self.depth > MAX_NESTING {
            return Err(format!("expression nested more than {MAX_NESTING} deep"));
        }
        self.depth += 1;
        let out = self.unary_at_depth();
        self.depth -= 1;
        out
    }
    fn unary_at_depth(&mut self) -> Result<(), String> {
        if self.eat('-') {
            self.unary()?;
            self.code.push(Op::Neg);
            Ok(())
        } else if self.eat('+') {
            self.unary()
        } else {
            self.power()
        }
    }
    fn power(&mut self) -> Result<(), String> {
        self.atom()?;
        if self.eat('^') {
            self.unary()?; // right-associative
            self.code.push(Op::Pow);
        }
        Ok(())
    }
    fn var(&mut self, name: String) {
        let k = match self.vars.iter().position(|v| *v == name) {
            Some(k) => k,
            None => {
                self.vars.push(name);
                self.vars.len() - 1
            }
        };
        self.code.push(Op::Var(k));
    }
    fn atom(&mut self) -> Result<(), String> {
        let tok = self.peek().cloned().ok_or("expression ends too early")?;
        self.pos += 1;
        match tok {
            Tok::Num(x) => self.code.push(Op::Const(x)),
            Tok::Var(name) => self.var(name),
            Tok::Ident(name) => {
                if let Some(f) = Func::from_name(&name) {
                    if !self.eat('(') {
                        return Err(format!("`{name}` must be followed by `(`"));
                    }
                    self.expr()?;
                    if !self.eat(')') {
                        return Err(format!("missing `)` after argument of `{name}`"));
                    }
                    self.code.push(Op::Call(f));
                } else if name == "pi" {
                    self.code.push(Op::Const(std::f64::consts::PI));
                } else {
                    self.var(name);
                }
            }
            Tok::Sym('(') => {
                self.expr()?;
                if !self.eat(')') {
                    return Err("missing `)`".into());
                }
            }
            Tok::Sym(c) => return Err(format!("unexpected `{c}`")),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deep_nesting_is_an_error_not_a_stack_overflow() {
        for text in ["(".repeat(100_000) + "1", "-".repeat(100_000) + "1", "1^".repeat(100_000) + "1"] {
            let e = Expr::parse(&text).unwrap_err();
            assert!(e.contains("nested more than 64"), "{e}");
        }
        // at the bound: 64 brackets or signs parse, 65 do not
        let brackets = |n: usize| "(".repeat(n) + "1" + &")".repeat(n);
        assert!(Expr::parse(&brackets(64)).is_ok());
        assert!(Expr::parse(&("-".repeat(64) + "1")).is_ok());
        assert!(Expr::parse(&brackets(65)).unwrap_err().contains("nested more than 64"));
    }

    #[test]
    fn scapula_form_and_gradient() {
        let (e, vars) = Expr::parse("-7 * cos (q[J5]) * cos (q[J4]) / 100").unwrap();
        assert_eq!(vars, vec!["J5", "J4"]);
        let x = [0.3, -0.2];
        let mut g = [0.0; 2];
        let v = e.eval(&x, &mut g);
        assert!((v + 0.07 * 0.3f64.cos() * 0.2f64.cos()).abs() < 1e-15);
        let h = 1e-6;
        for k in 0..2 {
            let mut xp = x;
            let mut xm = x;
            xp[k] += h;
            xm[k] -= h;
            let fd = (e.eval(&xp, &mut [0.0; 2]) - e.eval(&xm, &mut [0.0; 2])) / (2.0 * h);
            assert!((fd - g[k]).abs() < 1e-9, "k={k} fd={fd} g={}", g[k]);
        }
    }

    #[test]
    fn precedence_power_and_errors() {
        let (e, _) = Expr::parse("2 + 3 * x ^ 2 - -1").unwrap();
        let mut g = [0.0];
        assert_eq!(e.eval(&[2.0], &mut g), 15.0);
        assert_eq!(g[0], 12.0);
        assert!(Expr::parse("cos q[a]").is_err());
        assert!(Expr::parse("(1 + 2").is_err());
        assert!(Expr::parse("1 +").is_err());
        assert!(Expr::parse("").is_err());
        assert!(Expr::parse("1 $ 2").is_err());
    }
}
