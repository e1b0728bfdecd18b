method: selfmotion_ng
"pro\0file": tiny
