#!/usr/bin/env python3
"""Where the panic paths of an ARM (thumbv7em) ELF are: for every call into core::panicking /
slice indexing failures from a non-core function, the panic Location (file:line:col) loaded into
r0-r3 just before the call. Usage (docs/embedded.md):
  llvm-objdump -d --demangle ELF > DIS && scripts/panic-locations.py ELF DIS"""
import re
import struct
import sys

elf=sys.argv[1]; dis=open(sys.argv[2]).read().splitlines()
data=open(elf,'rb').read()
# section headers (ELF32 LE)
shoff=struct.unpack_from('<I',data,0x20)[0]; shentsize,shnum=struct.unpack_from('<HH',data,0x2e)
secs=[]
for i in range(shnum):
    name,typ,flags,addr,off,size=struct.unpack_from('<IIIIII',data,shoff+i*shentsize)
    if addr: secs.append((addr,off,size))
def rd(addr,n):
    for a,o,s in secs:
        if a<=addr<a+s: return data[o+addr-a:o+addr-a+n]
    return None
fn=None; regs={}
for line in dis:
    m=re.match(r'^[0-9a-f]+ <(.*)>:$',line)
    if m:
        if not m.group(1).startswith('$'): fn=m.group(1)
        regs={}; continue
    m=re.search(r'\tmovw\t(r\d+), #(\d+)',line)
    if m: regs[m.group(1)]=int(m.group(2)); continue
    m=re.search(r'\tmovt\t(r\d+), #(\d+)',line)
    if m: regs[m.group(1)]=regs.get(m.group(1),0)|(int(m.group(2))<<16); continue
    m=re.search(r'\tb(?:l|\.w)?\t0x[0-9a-f]+ <(core::panicking::[^>]*|core::slice::index::[^>]*|core::option::[^>]*|core::result::[^>]*)>',line)
    if m and fn and not fn.startswith('core::'):
        out=[]
        for r in ('r0','r1','r2','r3'):
            if r in regs:
                b=rd(regs[r],16)
                if b:
                    p,l,ln,col=struct.unpack('<IIII',b)
                    s=rd(p,l) if 0<l<300 else None
                    if s and s.endswith(b'.rs'): out.append(f"{s.decode()}:{ln}:{col}")
        print(fn[:90], '|', m.group(1)[:40], '|', ' '.join(out) or '?')
